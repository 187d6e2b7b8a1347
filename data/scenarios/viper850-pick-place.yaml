# The paper's study (Sec. 3) on cablepath's Viper 850 model: a cable from G3 (on L3) via G4 (on L4)
# to the end effector's fixed receptacle G6, over pick-and-place motions with place yaws -90..45 deg.
# Every key is documented in docs/SCENARIO.md. Lengths in mm and angles in degrees at this edge.
robot:
  urdf: ../robots/viper850/viper850.urdf
  tool_link: tcp
  # Joint speeds published for the Viper s650 (the 850's are not public), deg/s.
  max_velocity_deg_s: [328, 300, 375, 375, 375, 600]
  max_acceleration_deg_s2: [656, 600, 750, 750, 750, 1200]

fixtures:
  - name: pick_table
    box_mm: [300, 300, 120]
    xyz_mm: [500, 0, 60]
  - name: place_table
    box_mm: [300, 300, 120]
    xyz_mm: [400, 400, 60]
  - name: floor
    box_mm: [2000, 2000, 20]
    xyz_mm: [0, 0, -10]

motions:
  - name: yaw-90
    pick_and_place: {yaw_deg: -90, start_deg: [0, -90, 180, 0, 115, 180], dwell_s: 0.2}
  - name: yaw-75
    pick_and_place: {yaw_deg: -75, start_deg: [0, -90, 180, 0, 115, 180], dwell_s: 0.2}
  - name: yaw-60
    pick_and_place: {yaw_deg: -60, start_deg: [0, -90, 180, 0, 115, 180], dwell_s: 0.2}
  - name: yaw-45
    pick_and_place: {yaw_deg: -45, start_deg: [0, -90, 180, 0, 115, 180], dwell_s: 0.2}
  - name: yaw-30
    pick_and_place: {yaw_deg: -30, start_deg: [0, -90, 180, 0, 115, 180], dwell_s: 0.2}
  - name: yaw-15
    pick_and_place: {yaw_deg: -15, start_deg: [0, -90, 180, 0, 115, 180], dwell_s: 0.2}
  - name: yaw0
    pick_and_place: {yaw_deg: 0, start_deg: [0, -90, 180, 0, 115, 180], dwell_s: 0.2}
  - name: yaw15
    pick_and_place: {yaw_deg: 15, start_deg: [0, -90, 180, 0, 115, 180], dwell_s: 0.2}
  - name: yaw30
    pick_and_place: {yaw_deg: 30, start_deg: [0, -90, 180, 0, 115, 180], dwell_s: 0.2}
  - name: yaw45
    pick_and_place: {yaw_deg: 45, start_deg: [0, -90, 180, 0, 115, 180], dwell_s: 0.2}

# One dress pack for the whole cell: every yaw the line runs (docs/SCENARIO.md, "programs").
# Not in the paper, which optimises each motion on its own.
programs:
  - name: all-yaws
    motions: [yaw-90, yaw-75, yaw-60, yaw-45, yaw-30, yaw-15, yaw0, yaw15, yaw30, yaw45]

cable:                      # the Appendix's values (mass per metre: an assumption)
  pitch_mm: 5
  cylinder_length_mm: 3.5
  diameter_mm: 8
  mass_per_m_kg: 0.08
  stiffness_xyz_n_per_m: 1.0e7
  stiffness_twist_nm_per_rad: 1.5
  stiffness_bend_nm_per_rad: 7.1e-2
  damping_xyz_ns_per_m: 5.0e2
  damping_rot_nms_per_rad: 5.0e-2
  friction: 0.3

guides:                     # in cable order; candidates in the link's attachment frame
  - name: G3
    link: p3
    candidates: {x_mm: [0], y_mm: [-40, 0, 40], z_mm: [0, 20], roll_deg: [0], pitch_deg: [0], yaw_deg: [0]}
  - name: G4
    link: p4
    candidates: {x_mm: [0, 50], y_mm: [-50, 0, 50], z_mm: [0, 20], roll_deg: [0], pitch_deg: [0, 45], yaw_deg: [-90, 0, 90]}
  - name: G6
    link: g6
    fixed: {xyz_mm: [0, 0, 0], rpy_deg: [0, 0, 0]}

segments:
  - name: C3
    from: G3
    to: G4
    sub_segments: {min: 20, max: 60, step: 4}
  - name: C4
    from: G4
    to: G6
    sub_segments: {min: 40, max: 88, step: 4}

thresholds:
  impulse_ns: 0
  stretch_percent: 102
  curvature_mm: 48
robustness_r: 2
tie_break: [impulse, stretch, curvature]

simulation:
  dt_s: 0.001
  substeps: 1
  iterations: 1
  settle_s: 10                # bound on the dynamic settling where the static solve fails (docs/SCENARIO.md)
  settle_dt_s: 0.005
  contact_margin_mm: 2
  stop_at_first_violation: true

simulate:                   # the fixed cable for `cablepath simulate`
  motion: yaw0
  sub_segments: {C3: 32, C4: 64}
  guides:
    G3: {xyz_mm: [0, 0, 20], rpy_deg: [0, 0, 0]}
    G4: {xyz_mm: [50, 0, 20], rpy_deg: [0, 0, 0]}
  snapshot_times_s: [0, 1.0, 2.0]

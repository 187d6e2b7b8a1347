# A cut-down copy of the default study for the tests: few candidates, a short motion, and
# thresholds loose enough (contact allowed) that the pipeline finds an applicable PV.
robot:
  urdf: ../../data/robots/viper850/viper850.urdf
  tool_link: tcp
  max_velocity_deg_s: [328, 300, 375, 375, 375, 600]
  max_acceleration_deg_s2: [656, 600, 750, 750, 750, 1200]
fixtures:
  - name: pick_table
    box_mm: [300, 300, 120]
    xyz_mm: [500, 0, 60]
motions:
  - name: nod
    poses:
      - {joints_deg: [0, -90, 180, 0, 115, 180]}
      - {joints_deg: [10, -85, 175, 0, 115, 190]}
      - {joints_deg: [0, -90, 180, 0, 115, 180]}
  - name: turn-j4
    poses:
      - {joints_deg: [0, -90, 180, 0, 115, 180]}
      - {joints_deg: [0, -90, 180, 20, 115, 180]}
      - {joints_deg: [0, -90, 180, 0, 115, 180]}
# One dress pack for both motions (docs/SCENARIO.md, "programs"): turn-j4 rejects a C3 PV that
# nod accepts (C3:3, S3 = 32: turning J4 by 20 deg pulls its guides 165 mm apart, 3.4 % beyond
# its length, past the 103 % stretch threshold).
programs:
  - {name: both, motions: [nod, turn-j4]}
guides:
  - name: G3
    link: p3
    candidates: {y_mm: [0, 40], z_mm: [20]}
  - name: G4
    link: p4
    candidates: {x_mm: [0, 50], z_mm: [20]}
  - name: G6
    link: g6
    fixed: {xyz_mm: [0, 0, 0], rpy_deg: [0, 0, 0]}
segments:
  - {name: C3, from: G3, to: G4, sub_segments: {min: 32, max: 40, step: 4}}
  - {name: C4, from: G4, to: G6, sub_segments: {min: 60, max: 68, step: 4}}
thresholds: {impulse_ns: 1.0, stretch_percent: 103, curvature_mm: 5}
robustness_r: 1
simulation:
  dt_s: 0.002
  settle_s: 6
  stop_at_first_violation: false

robot: {urdf: robot.urdf, tool_link: tcp, max_velocity_deg_s: [328, 300, 375, 375, 375, 600]}
fixtures: [{name: t, box_mm: [300, 300, 120], xyz_mm: [500, 0, 60], rpy_deg: [0, 0, 10]}]
motions:
  - {name: a, pick_and_place: {yaw_deg: 45, start_deg: [0, -90, 180, 0, 115, 180], dwell_s: 0.1}}
  - {name: b, poses: [{xyz_mm: [500, 0, 170], rpy_deg: [180, 0, 0], dwell_s: 0.2}, {joints_deg: [0, -90, 180, 0, 115, 180]}]}
cable: {pitch_mm: 5, diameter_mm: 8, stiffness_bend_nm_per_rad: 0.071}
guides:
  - {name: G3, link: p3, candidates: {y_mm: [0, 40], z_mm: [20], yaw_deg: [0, 90]}}
  - {name: G6, link: g6, fixed: {xyz_mm: [0, 0, 0]}}
segments: [{name: C, sub_segments: {min: 60, max: 68, step: 4}}]
thresholds: {impulse_ns: 0, stretch_percent: 102, curvature_mm: 48}
tie_break: [stretch, impulse]
simulation: {dt_s: 0.002, substeps: 2, settle_s: 2, ignore_contacts: [t], gravity_m_s2: [0, 0, -9.8]}
simulate: {motion: a, sub_segments: {C: 64}, guides: {G3: {xyz_mm: [0, 40, 20]}}, snapshot_times_s: [0, 1]}

# A cell around a real arm with real meshes: the KUKA KR5 sixx R650 that Debian's dart-doc ships
# (binary STL collision meshes; its URDF world is y-up, hence the gravity below), standing on a
# floor plate. One cable segment runs from G1, a clamp on a post above the axis-3 housing (the
# `elbow` link: 80 mm ahead of axis 3, on the forearm's centre plane y = -68 mm, 280-320 mm above
# the axis, i.e. 140-180 mm above the housing's top at 143 mm, pitched 30 deg down toward the
# tool), to G2, a clamp on the palm 50 mm above the flange's axis. The cable hangs free between the
# two in a shallow arc above the forearm at rest; longer cables sag onto the forearm (not_settled),
# shorter ones cannot reach (too_short) or kink at a clamp. The motion is a transit: axis 1 swings
# 30 deg while axes 2 and 3 reach out and down and axis 5 keeps the palm level (J2 + J3 + J5 = 0).
robot:
  urdf: "/usr/share/doc/dart/data/urdf/KR5/KR5 sixx R650.urdf"
  tool_link: palm
  # max velocities: the URDF's <limit velocity>; accelerations 2x those per second.
fixtures:
  - name: floor
    box_mm: [2000, 20, 2000]
    xyz_mm: [0, -510, 0]
motions:
  - name: wave
    poses:
      - {name: home, joints_deg: [0, 0, 0, 0, 0, 0], dwell_s: 0.2}
      - {name: reach, joints_deg: [30, -20, 30, 0, -10, 0], dwell_s: 0.2}
      - {name: home, joints_deg: [0, 0, 0, 0, 0, 0]}
guides:
  - name: G1
    link: elbow
    candidates: {x_mm: [80], y_mm: [-68], z_mm: [280, 300, 320], pitch_deg: [30]}
  - name: G2
    link: palm
    fixed: {xyz_mm: [0, 0, 50], rpy_deg: [0, 0, 0]}
segments:
  - {name: C1, from: G1, to: G2, sub_segments: {min: 62, max: 68, step: 1}}
thresholds: {impulse_ns: 0, stretch_percent: 102, curvature_mm: 48}
robustness_r: 1
simulation:
  dt_s: 0.001
  gravity_m_s2: [0, -9.8, 0]
  # The static solve converges in 30-400 iterations for a free-hanging cable; where it does not
  # (a cable resting on the forearm), 2 s of damped settling decide (docs/MODEL.md).
  settle_s: 2
simulate:
  motion: wave
  sub_segments: {C1: 64}
  guides:
    G1: {xyz_mm: [80, -68, 300], rpy_deg: [0, 30, 0]}
  snapshot_times_s: [0.5]

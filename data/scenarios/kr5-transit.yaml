# A cell around a real arm with real meshes: the KUKA KR5 sixx R650 that Debian's dart-doc ships
# (binary STL collision meshes; its URDF world is y-up, hence the gravity below). One cable segment
# from a guide on the elbow to a guide on the palm, over a joint-space transit motion.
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
      - {name: reach, joints_deg: [30, -20, 20, 0, 30, 0], dwell_s: 0.2}
      - {name: home, joints_deg: [0, 0, 0, 0, 0, 0]}
guides:
  - name: G1
    link: elbow
    candidates: {x_mm: [0], y_mm: [-100, -80, -60], z_mm: [160]}
  - name: G2
    link: palm
    fixed: {xyz_mm: [0, 0, 50], rpy_deg: [0, 0, 0]}
segments:
  - {name: C1, from: G1, to: G2, sub_segments: {min: 76, max: 92, step: 2}}
thresholds: {impulse_ns: 0, stretch_percent: 102, curvature_mm: 48}
robustness_r: 1
simulation:
  dt_s: 0.001
  gravity_m_s2: [0, -9.8, 0]
  settle_s: 4
simulate:
  motion: wave
  sub_segments: {C1: 80}
  guides:
    G1: {xyz_mm: [0, -80, 160]}
  snapshot_times_s: [0.5]

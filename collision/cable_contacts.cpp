#include "collision/cable_contacts.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include <fcl/fcl.h>

#include "collision/segment_box.h"

namespace cablepath {

void ContactOptions::Validate() const {
  if (!(std::isfinite(margin) && margin >= 0.0)) {
    std::ostringstream os;
    os << "invalid contact margin [m] = " << margin;
    throw std::invalid_argument(os.str());
  }
  if (!(std::isfinite(friction) && friction >= 0.0)) {
    std::ostringstream os;
    os << "invalid contact friction = " << friction;
    throw std::invalid_argument(os.str());
  }
}

namespace {

fcl::Transform3d ToFcl(const Pose& x) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.linear() = x.q.toRotationMatrix();
  t.translation() = x.p;
  return t;
}

double DistanceToSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * d)).norm();
}

struct Box3 {
  Vec3 lo, hi;
  bool Overlaps(const Box3& o) const {
    return (lo.array() <= o.hi.array()).all() && (o.lo.array() <= hi.array()).all();
  }
};

// The whole cable's box, grown by `reach`.
Box3 CableBox(const std::vector<int>& sub_body, const ChainState& s, double reach) {
  Box3 cable{s.p[sub_body[0]], s.p[sub_body[0]]};
  for (size_t k = 1; k < sub_body.size(); ++k) {
    cable.lo = cable.lo.cwiseMin(s.p[sub_body[k]]);
    cable.hi = cable.hi.cwiseMax(s.p[sub_body[k]]);
  }
  cable.lo.array() -= reach;
  cable.hi.array() += reach;
  return cable;
}

}  // namespace

// The axis segment is a capsule this thin (m): GJK stays well conditioned, and the error it adds
// to a distance is far below the solver's.
constexpr double kAxisRadius = 1e-7;

struct CableContacts::Impl {
  std::shared_ptr<const CollisionWorld> world;
  ContactOptions options;
  double radius = 0, half_length = 0;
  std::vector<int> sub_body;  // body index of each sub-segment
  int num_obstacles = 0;
  std::vector<uint8_t> excluded;                 // [sub_segments * obstacles]
  std::shared_ptr<fcl::Capsuled> capsule, axis;  // the sub-segment, and its axis segment
  std::unique_ptr<fcl::CollisionObjectd> capsule_object, axis_object;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> obstacle_objects;
  std::vector<Pose> X_WG, X_WG_prev;           // obstacle poses, now and one step before
  std::vector<char> moving;                    // attached to a robot link
  std::vector<Box3> aabb;                      // world AABB per obstacle
  std::vector<Vec3> local_centre, local_half;  // obstacle's AABB in its own frame
  // The obstacles' local bounds as FCL computed them (CollisionGeometry's aabb_local, aabb_center,
  // aabb_radius), copied once: the world's geometry is shared by every thread's contacts, and
  // FCL's CollisionObject constructor recomputes those fields in place (computeLocalAABB; for a
  // mesh the radius passes through 0 and its partial squares), so reading them while another
  // thread made its objects gave a rotated mesh a too-small box now and then, a missed contact and
  // another record.
  std::vector<fcl::AABBd> fcl_local_aabb;
  std::vector<fcl::Vector3d> fcl_aabb_center;
  std::vector<double> fcl_aabb_radius;
  std::vector<char> is_box;       // boxes get the closed-form distance
  std::vector<char> is_cylinder;  // cylinders a convex line search
  std::vector<Vec3> cylinder;     // (radius, half length, -) of cylinders
  double dt = 1e-3;
  fcl::DistanceRequestd distance_request;
  fcl::DistanceResultd distance_result;
  fcl::CollisionRequestd collision_request;
  fcl::CollisionResultd collision_result;
  Quat q_BG;  // capsule axis (z) onto the body axis (x)

  // The obstacle's pose into its FCL object, and its world box as CollisionObject::computeAABB
  // forms it (the same operations, on the bounds copied at construction instead of the shared
  // geometry's; the object's own box is never used by the queries).
  void RefreshAabb(int o) {
    const fcl::Transform3d t = ToFcl(X_WG[o]);
    obstacle_objects[o]->setTransform(t);
    fcl::AABBd a;
    if (t.linear().isIdentity()) {
      a = fcl::translate(fcl_local_aabb[o], t.translation());
    } else {
      const fcl::Vector3d center = t * fcl_aabb_center[o];
      const fcl::Vector3d delta = fcl::Vector3d::Constant(fcl_aabb_radius[o]);
      a.min_ = center - delta;
      a.max_ = center + delta;
    }
    aabb[o] = Box3{a.min_, a.max_};
  }

  // Distance (m) of a sub-segment's axis segment from an obstacle and the nearest points (world);
  // ok = false when the query failed (an exception or a non-finite result).
  struct AxisDistance {
    bool ok = false;
    double distance = 0.0;
    Vec3 on_axis = Vec3::Zero(), on_obstacle = Vec3::Zero();
    Vec3 a_G = Vec3::Zero(), b_G = Vec3::Zero(), on_axis_G = Vec3::Zero();  // boxes, cylinders: shape frame
  };
  // Detect's stages (below).
  bool NearObstacle(const ChainState& s, int b, int o, double reach) const;
  // Body b's axis segment (its ends a, b) in the frame of obstacle o.
  void AxisInShape(const ChainState& s, int b, int o, Vec3& a_G, Vec3& b_G) const;
  AxisDistance PrimitiveDistance(const ChainState& s, int b, int o) const;
  AxisDistance FclDistance(const ChainState& s, int b, int o, const fcl::Transform3d& X);
  // The plane of body b whose axis (a_G, b_G in the shape's frame) is inside box or cylinder o;
  // its deepest point (shape frame) and the face of its normal (SegmentPenetration::face).
  ContactPlane PrimitivePenetration(const ChainState& s, int b, int o, const Vec3& a_G, const Vec3& b_G,
                                    Vec3* deepest_G, int* face) const;
  // Appends a plane for each end of body b's axis (a_G, b_G) within the margin of box or cylinder
  // o, other than `nearest_G` (the axis point of the plane just made for b and o); with `face` >= 0,
  // only an end whose nearest point is on that face.
  void EndContacts(const ChainState& s, int b, int o, const Vec3& a_G, const Vec3& b_G, const Vec3& nearest_G, int face,
                   std::vector<ContactPlane>& out) const;
  // Appends the planes of body b inside obstacle o; returns the number of failed queries.
  int Penetration(const ChainState& s, int b, int o, const fcl::Transform3d& X, std::vector<ContactPlane>& out);

  Vec3 ObstacleVelocity(int o, const Vec3& p_W) const {
    if (!moving[o]) return Vec3::Zero();  // a fixture (X_WG_prev == X_WG: the same zero)
    const Vec3 p_G = X_WG[o].Inverse() * p_W;
    return (X_WG[o] * p_G - X_WG_prev[o] * p_G) / dt;
  }

  // The contact plane through `point` on obstacle o with outward `normal`, acting on the point
  // `on_body` (world) of body b.
  ContactPlane Plane(const ChainState& s, int b, int o, const Vec3& point, const Vec3& normal,
                     const Vec3& on_body) const {
    ContactPlane c;
    c.body = b;
    c.normal = normal;
    c.point = point;
    c.r_local = s.q[b].conjugate() * (on_body - s.p[b]);
    c.obstacle_velocity = ObstacleVelocity(o, point);
    c.friction = options.friction;
    return c;
  }
};

CableContacts::CableContacts(std::shared_ptr<const CollisionWorld> world, const Cable& cable,
                             const ContactOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.Validate();
  Impl& m = *impl_;
  m.world = std::move(world);
  m.options = options;
  m.radius = 0.5 * cable.properties().diameter;
  m.half_length = 0.5 * cable.properties().pitch;
  for (int k = 0; k < cable.sub_segments(); ++k) {
    m.sub_body.push_back(cable.BodyOf(k));
  }
  m.num_obstacles = m.world->num_obstacles();
  m.excluded.assign(static_cast<size_t>(cable.sub_segments()) * m.num_obstacles, 0);
  m.capsule = std::make_shared<fcl::Capsuled>(m.radius, 2.0 * m.half_length);
  m.capsule->computeLocalAABB();
  m.capsule_object = std::make_unique<fcl::CollisionObjectd>(m.capsule);
  m.axis = std::make_shared<fcl::Capsuled>(kAxisRadius, 2.0 * m.half_length);
  m.axis->computeLocalAABB();
  m.axis_object = std::make_unique<fcl::CollisionObjectd>(m.axis);
  {
    // Every thread's contacts over one world rewrite its geometries' local bounds as they make
    // their FCL objects (above): one at a time, each copying the bounds while it holds the lock.
    static std::mutex shared_geometry;
    const std::lock_guard<std::mutex> lock(shared_geometry);
    for (const auto& o : m.world->obstacles()) {
      m.obstacle_objects.push_back(std::make_unique<fcl::CollisionObjectd>(o.geometry));
      m.X_WG.push_back(o.X_LG);
      m.fcl_local_aabb.push_back(o.geometry->aabb_local);
      m.fcl_aabb_center.push_back(o.geometry->aabb_center);
      m.fcl_aabb_radius.push_back(o.geometry->aabb_radius);
    }
  }
  m.X_WG_prev = m.X_WG;
  for (const auto& o : m.world->obstacles()) {
    m.moving.push_back(o.link >= 0);
    m.is_box.push_back(o.geometry->getNodeType() == fcl::GEOM_BOX);
    m.is_cylinder.push_back(o.geometry->getNodeType() == fcl::GEOM_CYLINDER);
    if (m.is_cylinder.back()) {
      const auto& cyl = static_cast<const fcl::Cylinderd&>(*o.geometry);
      m.cylinder.push_back(Vec3(cyl.radius, 0.5 * cyl.lz, 0));
    } else {
      m.cylinder.push_back(Vec3::Zero());
    }
    const fcl::AABBd& a = m.fcl_local_aabb[m.moving.size() - 1];  // this obstacle's
    m.local_centre.push_back(0.5 * (a.min_ + a.max_));
    m.local_half.push_back(0.5 * (a.max_ - a.min_));
  }
  m.aabb.resize(m.num_obstacles);
  for (int o = 0; o < m.num_obstacles; ++o) m.RefreshAabb(o);
  m.distance_request.enable_nearest_points = true;
  // Unsigned distance only: FCL's signed distance runs libccd's EPA, whose internal assertion
  // aborts the process on some degenerate penetrations in Debian's build (seen with a capsule
  // deep in a box). Penetration is handled by collide(), which uses MPR.
  m.distance_request.enable_signed_distance = false;
  m.distance_request.gjk_solver_type = fcl::GST_LIBCCD;
  m.collision_request.enable_contact = true;
  m.collision_request.num_max_contacts = 4;
  m.q_BG = Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()));
}

CableContacts::~CableContacts() = default;

void CableContacts::Exclude(int sub_segment, int obstacle) {
  impl_->excluded[static_cast<size_t>(sub_segment) * impl_->num_obstacles + obstacle] = 1;
}

void CableContacts::SetLinkPoses(const std::vector<Pose>& X_WL, double dt) {
  Impl& m = *impl_;
  m.dt = dt;
  const auto& obs = m.world->obstacles();
  for (int o = 0; o < m.num_obstacles; ++o) {
    if (obs[o].link < 0) continue;
    m.X_WG_prev[o] = m.X_WG[o];
    m.X_WG[o] = X_WL[obs[o].link] * obs[o].X_LG;
    m.RefreshAabb(o);
  }
}

// --- Detect's stages ------------------------------------------------------------------------
// 1. Broad phase: the cable's box against an obstacle's world AABB, then one sub-segment's
//    bounding sphere against it and against the obstacle's box in its own frame.
// 2. Primitive shapes: boxes (closed form) and cylinders (convex line search), the distance of
//    the sub-segment's axis segment in the shape's frame.
// 3. FCL: any other shape (meshes), FCL's GJK distance of the axis segment.
// 4. Penetration: where the axis is inside the obstacle, the axis's deepest point (closed form
//    for boxes and cylinders), or FCL's contacts of the whole capsule (meshes).
// 5. The ends (boxes and cylinders): a plane for each end of the axis within the margin, besides
//    the nearest (or deepest) point's. A sub-segment lying along a face has its nearest point at
//    whichever end is lower, which jumps from one end to the other as the sub-segment tilts; one
//    contact there makes it rock from end to end (the start state's static solve then cycles
//    between the two, never converging). Held at both ends, it lies on the face as a rod does.
//    For an axis inside, only the ends nearest to the deepest point's face: pushes toward
//    different faces would pull the cable apart inside the obstacle.
// A contact within the margin of stages 2-3 is one plane, stage 4's one for a box or cylinder
// (each up to three with stage 5), or one per FCL contact for a mesh.

bool CableContacts::Impl::NearObstacle(const ChainState& s, int b, int o, double reach) const {
  const Box3 sphere{s.p[b].array() - reach, s.p[b].array() + reach};
  if (!sphere.Overlaps(aabb[o])) return false;
  const Vec3 p_G = X_WG[o].q.conjugate() * (s.p[b] - X_WG[o].p) - local_centre[o];
  return !(p_G.cwiseAbs().array() > local_half[o].array() + reach).any();
}

void CableContacts::Impl::AxisInShape(const ChainState& s, int b, int o, Vec3& a_G, Vec3& b_G) const {
  const Quat q_GW = X_WG[o].q.conjugate();
  const Vec3 half_axis = s.q[b] * Vec3(half_length, 0, 0);
  a_G = q_GW * (s.p[b] - half_axis - X_WG[o].p);
  b_G = q_GW * (s.p[b] + half_axis - X_WG[o].p);
}

CableContacts::Impl::AxisDistance CableContacts::Impl::PrimitiveDistance(const ChainState& s, int b, int o) const {
  Vec3 a_G, b_G;
  AxisInShape(s, b, o, a_G, b_G);
  const SegmentBoxResult sb = is_box[o] ? SegmentBoxDistance(a_G, b_G, local_half[o])
                                        : SegmentCylinderDistance(a_G, b_G, cylinder[o].x(), cylinder[o].y());
  return AxisDistance{true, sb.distance, X_WG[o] * sb.on_segment, X_WG[o] * sb.on_box, a_G, b_G, sb.on_segment};
}

ContactPlane CableContacts::Impl::PrimitivePenetration(const ChainState& s, int b, int o, const Vec3& a_G,
                                                       const Vec3& b_G, Vec3* deepest_G, int* face) const {
  const SegmentPenetration sp = is_box[o] ? SegmentBoxPenetration(a_G, b_G, local_half[o])
                                          : SegmentCylinderPenetration(a_G, b_G, cylinder[o].x(), cylinder[o].y());
  // The plane is the nearest face's, through its point; the body's point is the capsule's
  // surface below the axis's deepest point (its gap: -(depth + radius)).
  const Vec3 normal = X_WG[o].q * sp.normal;
  *deepest_G = sp.on_segment;
  *face = sp.face;
  return Plane(s, b, o, X_WG[o] * sp.on_surface, normal, X_WG[o] * sp.on_segment - radius * normal);
}

void CableContacts::Impl::EndContacts(const ChainState& s, int b, int o, const Vec3& a_G, const Vec3& b_G,
                                      const Vec3& nearest_G, int face, std::vector<ContactPlane>& out) const {
  for (const Vec3* end : {&a_G, &b_G}) {
    const Vec3& end_G = *end;
    // The nearest point's own end: already a plane. The searches place a nearest point at an end
    // to within 2e-9 of the axis's length.
    if ((nearest_G - end_G).norm() <= 2e-6 * half_length) continue;
    const PointNearest pn = is_box[o] ? PointBoxNearest(end_G, local_half[o])
                                      : PointCylinderNearest(end_G, cylinder[o].x(), cylinder[o].y());
    if (pn.signed_distance - radius > options.margin) continue;
    if (face >= 0 && pn.face != face) continue;
    const Vec3 normal = X_WG[o].q * pn.normal;
    out.push_back(Plane(s, b, o, X_WG[o] * pn.on_surface, normal, X_WG[o] * end_G - radius * normal));
  }
}

CableContacts::Impl::AxisDistance CableContacts::Impl::FclDistance(const ChainState& s, int b, int o,
                                                                   const fcl::Transform3d& X) {
  // FCL's GJK distance (libccd), no EPA (Debian's build of its EPA asserts on some degenerate
  // penetrations). A query that throws or gives non-finite output yields no contact this
  // substep rather than failing the run.
  AxisDistance r;
  axis_object->setTransform(X);
  axis_object->computeAABB();
  distance_result.clear();
  try {
    fcl::distance(axis_object.get(), obstacle_objects[o].get(), distance_request, distance_result);
  } catch (const std::exception&) {
    return r;
  }
  r.distance = distance_result.min_distance - kAxisRadius;
  r.on_axis = distance_result.nearest_points[0];
  r.on_obstacle = distance_result.nearest_points[1];
  if (!(std::isfinite(r.distance) && r.on_axis.allFinite() && r.on_obstacle.allFinite())) return r;
  // FCL returns the pair in the order it computed it: for a shape against a mesh (BVH), the
  // mesh's point comes first. The axis point is the one on the axis segment.
  const Vec3 half_axis = s.q[b] * Vec3(half_length, 0, 0);
  if (DistanceToSegment(r.on_obstacle, s.p[b] - half_axis, s.p[b] + half_axis) <
      DistanceToSegment(r.on_axis, s.p[b] - half_axis, s.p[b] + half_axis))
    std::swap(r.on_axis, r.on_obstacle);
  r.ok = true;
  return r;
}

int CableContacts::Impl::Penetration(const ChainState& s, int b, int o, const fcl::Transform3d& X,
                                     std::vector<ContactPlane>& out) {
  // Axis inside the obstacle (penetration beyond one radius): FCL's contacts (MPR for
  // primitives, per triangle for meshes). Their normal convention differs between shape pairs,
  // so the normal is oriented to point from the contact toward the capsule's centre.
  int failed = 0;
  capsule_object->setTransform(X);
  capsule_object->computeAABB();
  collision_result.clear();
  try {
    fcl::collide(capsule_object.get(), obstacle_objects[o].get(), collision_request, collision_result);
  } catch (const std::exception&) {
    return 1;
  }
  for (size_t i = 0; i < collision_result.numContacts(); ++i) {
    const fcl::Contactd& fc = collision_result.getContact(i);
    Vec3 nrm = fc.normal;
    if (!(nrm.allFinite() && nrm.norm() > 0.5 && fc.pos.allFinite() && std::isfinite(fc.penetration_depth))) {
      ++failed;
      continue;
    }
    nrm.normalize();
    if (nrm.dot(s.p[b] - fc.pos) < 0.0) nrm = -nrm;
    const double depth = std::max(0.0, fc.penetration_depth);
    // Position taken as the midpoint of the penetration segment.
    out.push_back(Plane(s, b, o, fc.pos + 0.5 * depth * nrm, nrm, fc.pos - 0.5 * depth * nrm));
  }
  return failed;
}

void CableContacts::Detect(const ChainModel& model, const ChainState& s, std::vector<ContactPlane>& out) {
  (void)model;
  Impl& m = *impl_;
  narrow_queries_ = 0;
  const int n = static_cast<int>(m.sub_body.size());
  if (n == 0 || m.num_obstacles == 0) return;
  const double reach = m.half_length + m.radius + m.options.margin;
  const Box3 cable = CableBox(m.sub_body, s, reach);
  for (int o = 0; o < m.num_obstacles; ++o) {
    if (!cable.Overlaps(m.aabb[o])) continue;  // 1. broad phase, the cable
    for (int k = 0; k < n; ++k) {
      if (m.excluded[static_cast<size_t>(k) * m.num_obstacles + o]) continue;
      const int b = m.sub_body[k];
      if (!m.NearObstacle(s, b, o, reach)) continue;  // 1. broad phase, the sub-segment
      ++narrow_queries_;
      if (m.options.inject_query_failures) {  // fault injection (docs/RELIABILITY.md)
        ++failed_queries_;
        continue;
      }
      // Distance of the capsule's axis segment: the capsule's signed distance is that minus the
      // radius, exact while the axis stays outside the obstacle (penetration up to one radius).
      const bool primitive = m.is_box[o] || m.is_cylinder[o];
      fcl::Transform3d X;
      if (!primitive) X = ToFcl(Pose{s.p[b], (s.q[b] * m.q_BG).normalized()});
      const Impl::AxisDistance d = primitive ? m.PrimitiveDistance(s, b, o)  // 2.
                                             : m.FclDistance(s, b, o, X);    // 3.
      if (!d.ok) {
        ++failed_queries_;
        continue;
      }
      if (d.distance - m.radius > m.options.margin) continue;
      if (d.distance > 1e-9) {
        const Vec3 normal = (d.on_axis - d.on_obstacle) / (d.on_axis - d.on_obstacle).norm();
        out.push_back(m.Plane(s, b, o, d.on_obstacle, normal, d.on_axis - m.radius * normal));
        if (primitive) m.EndContacts(s, b, o, d.a_G, d.b_G, d.on_axis_G, -1, out);  // 5.
        continue;
      }
      if (primitive) {  // 4. the axis inside a box or cylinder: its deepest point, closed form
        int face = -1;
        Vec3 deepest_G;
        out.push_back(m.PrimitivePenetration(s, b, o, d.a_G, d.b_G, &deepest_G, &face));
        m.EndContacts(s, b, o, d.a_G, d.b_G, deepest_G, face, out);  // 5., the same face only
        continue;
      }
      failed_queries_ += m.Penetration(s, b, o, X, out);  // 4. inside a mesh: FCL
    }
  }
}

}  // namespace cablepath

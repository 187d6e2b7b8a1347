// cablepath python: a cable between guides, stepped from Python with NumPy arrays of poses.
//
// This is the only file of the module that holds the engine's state and workspace (through the
// C++ API of engine/ and cable/: Cable, ChainState, ChainWorkspace, StepResult, Step, MeasureCable, Settle,
// Equilibrate); when that API changes, this file is the one to adapt.
#include <pybind11/stl.h>

#include <memory>

#include "cable/cable.h"
#include "engine/equilibrium.h"
#include "engine/settle.h"
#include "python/bindings.h"

namespace cablepath::python {
namespace {

// At most a scenario's 10 000 sub-segments per segment (optimize/scenario.h, as the command line):
// 10^9 once allocated without end.
inline void CheckSubSegments(const std::vector<int>& sub_segments) {
  for (size_t m = 0; m < sub_segments.size(); ++m)
    if (sub_segments[m] > kMaxSubSegmentsPerSegment)
      throw std::invalid_argument("sub_segments[" + std::to_string(m) + "] = " + std::to_string(sub_segments[m]) +
                                  " (at most 10 000)");
}

// A simulation starts from a finite curve: a NaN roll (the library lays it, NaN poses and all,
// for the step to report) is refused here, where Python gives it.
inline void CheckBulgeRoll(const std::vector<double>& bulge_roll) {
  for (size_t m = 0; m < bulge_roll.size(); ++m)
    if (!std::isfinite(bulge_roll[m]))
      throw std::invalid_argument("invalid bulge_roll[" + std::to_string(m) + "]: " + std::to_string(bulge_roll[m]) +
                                  " (must be finite, rad)");
}

// One simulation of a cable: the shared immutable cable, its state and its workspace.
class CableSimulation {
 public:
  // The cable laid between `X_WG` (one pose per guide, Cable::InitialPoses) at rest.
  CableSimulation(std::shared_ptr<const Cable> cable, const DoubleArray& X_WG, const StepOptions& options,
                  const std::vector<double>& bulge_roll)
      : cable_(std::move(cable)), options_(options), ws_(cable_->model()), result_(cable_->model()) {
    options_.Validate();
    if (!bulge_roll.empty() && static_cast<int>(bulge_roll.size()) != cable_->num_segments())
      throw std::invalid_argument("bulge_roll: expected " + std::to_string(cable_->num_segments()) +
                                  " values (one per segment), got " + std::to_string(bulge_roll.size()));
    CheckBulgeRoll(bulge_roll);
    const std::vector<Pose> guides = PosesFromArray(X_WG, "X_WG", cable_->num_guides());
    state_ = ChainState::AtRest(cable_->InitialPoses(guides, bulge_roll));
    for (int k = 0; k < cable_->sub_segments(); ++k) sub_body_.push_back(cable_->BodyOf(k));
    for (int g = 0; g < cable_->num_guides(); ++g) guide_body_.push_back(cable_->GuideBody(g));
  }

  // Moves the guides to `X_WG` over the next step (None: they stay) and steps once.
  DoubleArray Step(const py::object& X_WG) {
    if (!X_WG.is_none()) {
      const std::vector<Pose> guides = PosesFromArray(X_WG.cast<DoubleArray>(), "X_WG", cable_->num_guides());
      for (size_t g = 0; g < guides.size(); ++g) state_.kinematic_target[guide_body_[g]] = guides[g];
    }
    {
      py::gil_scoped_release release;
      cablepath::Step(cable_->model(), state_, options_, ws_, result_);
    }
    return SubSegmentPoses();
  }

  bool Settle(double max_time, double speed_tol, int calm_steps) {
    py::gil_scoped_release release;
    return cablepath::Settle(cable_->model(), state_, options_, ws_, max_time, speed_tol, calm_steps);
  }

  EquilibriumReport Equilibrate(const EquilibriumOptions& options) {
    py::gil_scoped_release release;
    return cablepath::Equilibrate(cable_->model(), state_, options, ws_);
  }

  DoubleArray SubSegmentPoses() const { return ArrayFromPoses(Poses(), sub_body_); }
  DoubleArray GuidePoses() const { return ArrayFromPoses(Poses(), guide_body_); }
  DoubleArray BodyPoses() const { return ArrayFromPoses(Poses()); }
  CableMetrics Metrics() const { return MeasureCable(*cable_, state_, result_); }

  // Per joint: stretch rate (Condition 2) and curvature radius (m, Condition 3).
  DoubleArray PerJoint(double (*f)(const Cable&, const ChainState&, int)) const {
    const int n = cable_->model().num_joints();
    DoubleArray a(py::ssize_t{n});
    auto v = a.mutable_unchecked<1>();
    for (int j = 0; j < n; ++j) v(j) = f(*cable_, state_, j);
    return a;
  }

  const std::shared_ptr<const Cable>& cable() const { return cable_; }
  const ChainState& state() const { return state_; }
  const StepOptions& options() const { return options_; }

 private:
  std::vector<Pose> Poses() const {
    std::vector<Pose> poses(state_.p.size());
    for (size_t i = 0; i < poses.size(); ++i) poses[i] = Pose{state_.p[i], state_.q[i]};
    return poses;
  }
  std::shared_ptr<const Cable> cable_;
  StepOptions options_;
  ChainState state_;
  ChainWorkspace ws_;
  StepResult result_;  // the last step's outputs (joint forces, contact impulses)
  std::vector<int> sub_body_, guide_body_;
};

}  // namespace

void BindCable(py::module_& m) {
  py::class_<Cable, std::shared_ptr<Cable>>(m, "Cable",
                                            "A cable as a chain: segments of sub-segments between kinematic guides "
                                            "(cable/cable.h). Immutable; share it between simulations.")
      .def_static(
          "between_guides",
          [](const CableProperties& props, int sub_segments, const DoubleArray& gravity) {
            CheckSubSegments({sub_segments});
            return std::make_shared<Cable>(
                Cable::BetweenGuides(props, sub_segments, Vec3FromArray(gravity, "gravity")));
          },
          py::arg("properties"), py::arg("sub_segments"), py::arg("gravity") = std::vector<double>{0, 0, -9.8},
          "One segment of `sub_segments` (>= 2) sub-segments between guides 0 and 1; gravity in m/s^2.")
      .def_static(
          "through_guides",
          [](const CableProperties& props, const std::vector<int>& sub_segments, const DoubleArray& gravity) {
            CheckSubSegments(sub_segments);
            return std::make_shared<Cable>(
                Cable::ThroughGuides(props, sub_segments, Vec3FromArray(gravity, "gravity")));
          },
          py::arg("properties"), py::arg("sub_segments"), py::arg("gravity") = std::vector<double>{0, 0, -9.8},
          "Segment m of sub_segments[m] sub-segments from guide m to guide m + 1 (the whole cable, Sec. 5.2).")
      // A copy: the cable's properties are fixed at its build (a reference let Python change them
      // under the cable, unchecked).
      .def_property_readonly("properties", [](const Cable& c) { return c.properties(); })
      .def_property_readonly("sub_segments", &Cable::sub_segments, "total over all segments")
      .def_property_readonly("num_segments", &Cable::num_segments)
      .def_property_readonly("num_guides", &Cable::num_guides)
      .def_property_readonly("segment_sizes", &Cable::segment_sizes)
      .def_property_readonly("num_joints", [](const Cable& c) { return c.model().num_joints(); })
      .def(
          "initial_poses",
          [](const Cable& c, const DoubleArray& X_WG, const std::vector<double>& bulge_roll) {
            CheckBulgeRoll(bulge_roll);
            const std::vector<Pose> guides = PosesFromArray(X_WG, "X_WG", c.num_guides());
            std::vector<int> subs;
            for (int k = 0; k < c.sub_segments(); ++k) subs.push_back(c.BodyOf(k));
            return ArrayFromPoses(c.InitialPoses(guides, bulge_roll), subs);
          },
          py::arg("X_WG"), py::arg("bulge_roll") = std::vector<double>{},
          "The sub-segments' initial poses (n, 7) for guide poses X_WG (num_guides, 7).");

  py::class_<CableMetrics>(m, "CableMetrics", "Conditions 1-3's quantities of one state (cable/cable.h).")
      .def_readonly("max_stretch", &CableMetrics::max_stretch, "ratio (1 = rest), max over joints")
      .def_readonly("max_stretch_joint", &CableMetrics::max_stretch_joint)
      .def_readonly("min_curvature_radius", &CableMetrics::min_curvature_radius, "m, min over joints (inf: straight)")
      .def_readonly("min_curvature_joint", &CableMetrics::min_curvature_joint)
      .def_readonly("max_impulse", &CableMetrics::max_impulse, "N s, normal contact impulse of the last step")
      .def_readonly("max_impulse_sub_segment", &CableMetrics::max_impulse_sub_segment);

  py::class_<EquilibriumOptions>(m, "EquilibriumOptions",
                                 "Options of the static solve (engine/equilibrium.h). Keyword arguments set fields.")
      .def(py::init([](const py::kwargs& kwargs) {
        auto o = std::make_unique<EquilibriumOptions>();
        SetFields(py::cast(o.get(), py::return_value_policy::reference), kwargs, "EquilibriumOptions");
        return o;
      }))
      .def_readwrite("first_step", &EquilibriumOptions::first_step, "s")
      .def_readwrite("max_step", &EquilibriumOptions::max_step, "s")
      .def_readwrite("max_time", &EquilibriumOptions::max_time, "s")
      .def_readwrite("max_iterations", &EquilibriumOptions::max_iterations)
      .def_readwrite("force_tolerance", &EquilibriumOptions::force_tolerance, "N")
      .def_readwrite("move_tolerance", &EquilibriumOptions::move_tolerance, "m")
      .def_readwrite("spin_radius", &EquilibriumOptions::spin_radius, "m")
      .def_readwrite("trust_radius", &EquilibriumOptions::trust_radius, "m")
      .def_readwrite("free_trust_radius", &EquilibriumOptions::free_trust_radius, "m")
      .def_readwrite("inner_iterations", &EquilibriumOptions::inner_iterations)
      .def_readwrite("contact_stiffness", &EquilibriumOptions::contact_stiffness, "N/m")
      .def_readwrite("contact_huber_depth", &EquilibriumOptions::contact_huber_depth, "m");
  py::class_<EquilibriumReport>(m, "EquilibriumReport")
      .def_readonly("converged", &EquilibriumReport::converged)
      .def_readonly("iterations", &EquilibriumReport::iterations)
      .def_readonly("accepted", &EquilibriumReport::accepted)
      .def_readonly("time", &EquilibriumReport::time, "s, summed pseudo-time")
      .def_readonly("residual_force", &EquilibriumReport::residual_force, "N")
      .def_readonly("residual_torque", &EquilibriumReport::residual_torque, "N m")
      .def_readonly("last_move", &EquilibriumReport::last_move, "m");

  py::class_<CableSimulation>(m, "CableSimulation",
                              "One simulation of a cable: its state and workspace. Poses are (n, 7) arrays of rows "
                              "[x, y, z, qw, qx, qy, qz] (m, unit quaternion).")
      .def(py::init<std::shared_ptr<const Cable>, const DoubleArray&, const StepOptions&, const std::vector<double>&>(),
           py::arg("cable"), py::arg("X_WG"), py::arg("options") = StepOptions{},
           py::arg("bulge_roll") = std::vector<double>{},
           "The cable laid between the guide poses X_WG (num_guides, 7), at rest. Raises ValueError naming the "
           "argument, row and value.")
      .def("step", &CableSimulation::Step, py::arg("X_WG") = py::none(),
           "Moves the guides to X_WG (num_guides, 7) over the next step (None: they stay), steps options.dt and "
           "returns the sub-segment poses (sub_segments, 7). A simulation that went wrong shows in `status`; "
           "further steps then do nothing.")
      .def("settle", &CableSimulation::Settle, py::arg("max_time"), py::arg("speed_tol") = 1e-5,
           py::arg("calm_steps") = 20,
           "Steps with the guides held until every body is slower than speed_tol (m/s) for calm_steps steps, or "
           "max_time (s) has passed; returns whether it settled.")
      .def("equilibrate", &CableSimulation::Equilibrate, py::arg("options") = EquilibriumOptions{},
           "Moves the state to its static equilibrium with the guides held (engine/equilibrium.h).")
      .def_property_readonly("poses", &CableSimulation::SubSegmentPoses, "sub-segment poses (sub_segments, 7)")
      .def_property_readonly("guide_poses", &CableSimulation::GuidePoses, "guide poses (num_guides, 7)")
      .def_property_readonly("body_poses", &CableSimulation::BodyPoses, "every body of the chain, in chain order")
      .def("metrics", &CableSimulation::Metrics, "stretch, curvature and contact impulse of the current state")
      .def(
          "stretch", [](const CableSimulation& s) { return s.PerJoint(&JointStretch); },
          "per joint: centre distance / rest distance")
      .def(
          "curvature_radius", [](const CableSimulation& s) { return s.PerJoint(&JointCurvatureRadius); },
          "per joint: m, +inf where straight")
      .def_property_readonly("cable", &CableSimulation::cable)
      .def_property_readonly(
          "options", [](const CableSimulation& s) { return s.options(); }, "a copy of the step options")
      .def_property_readonly(
          "time", [](const CableSimulation& s) { return s.state().time; }, "s")
      .def_property_readonly("steps", [](const CableSimulation& s) { return s.state().step; })
      .def_property_readonly("status", [](const CableSimulation& s) { return s.state().status; });
}

}  // namespace cablepath::python

// cablepath python: the extension module `cablepath._cablepath` (imported by the package
// cablepath, python/cablepath/__init__.py). This file: the cable's properties, the step options,
// and the Appendix's cantilever with its elastica reference. SI units throughout (m, kg, s, rad,
// N); errors are the library's exceptions, std::invalid_argument as ValueError and
// std::runtime_error as RuntimeError, with their messages unchanged.
#include <pybind11/stl.h>

#include "cable/cantilever.h"
#include "cable/elastica.h"
#include "python/bindings.h"

namespace cablepath::python {
namespace {

void BindProperties(py::module_& m) {
  py::class_<CableProperties>(m, "CableProperties",
                              "Physical properties of a cable and its discretisation (SI units; defaults: the paper's "
                              "AWG28x5P cable, docs/MODEL.md). Keyword arguments set fields.")
      .def(py::init([](const py::kwargs& kwargs) {
        auto p = std::make_unique<CableProperties>();
        SetFields(py::cast(p.get(), py::return_value_policy::reference), kwargs, "CableProperties");
        return p;
      }))
      .def_readwrite("pitch", &CableProperties::pitch, "m, sub-segment pitch l_ss")
      .def_readwrite("cylinder_length", &CableProperties::cylinder_length,
                     "m, rigid cylinder of a sub-segment (collision geometry)")
      .def_readwrite("diameter", &CableProperties::diameter, "m")
      .def_readwrite("mass_per_length", &CableProperties::mass_per_length, "kg/m")
      .def_readwrite("stiffness_xyz", &CableProperties::stiffness_xyz, "N/m, kappa_x,y,z")
      .def_readwrite("stiffness_twist", &CableProperties::stiffness_twist, "N m/rad, kappa_phi")
      .def_readwrite("stiffness_bend", &CableProperties::stiffness_bend, "N m/rad, kappa_theta = kappa_psi")
      .def_readwrite("damping_xyz", &CableProperties::damping_xyz, "N s/m")
      .def_readwrite("damping_rot", &CableProperties::damping_rot, "N m s/rad")
      .def_readwrite("friction", &CableProperties::friction, "Coulomb coefficient")
      .def("validate", &CableProperties::Validate, "Raises ValueError naming the field and its value.")
      .def("bending_rigidity", &CableProperties::BendingRigidity, "EI = kappa_theta l_ss (N m^2)")
      .def("torsional_rigidity", &CableProperties::TorsionalRigidity, "GJ = kappa_phi l_ss (N m^2)")
      .def("axial_rigidity", &CableProperties::AxialRigidity, "EA = kappa_x l_ss (N)");

  py::class_<StepOptions>(m, "StepOptions", "Options of a solver step (engine/solver.h). Keyword arguments set fields.")
      .def(py::init([](const py::kwargs& kwargs) {
        auto o = std::make_unique<StepOptions>();
        SetFields(py::cast(o.get(), py::return_value_policy::reference), kwargs, "StepOptions");
        return o;
      }))
      .def_readwrite("dt", &StepOptions::dt, "s, one step")
      .def_readwrite("substeps", &StepOptions::substeps)
      .def_readwrite("iterations", &StepOptions::iterations, "joint+contact iterations per substep")
      .def_readwrite("contact_iterations", &StepOptions::contact_iterations)
      .def_readwrite("max_speed", &StepOptions::max_speed, "m/s, faster is reported as diverged")
      .def_readwrite("max_distance", &StepOptions::max_distance, "m, farther from the origin is diverged")
      .def_readwrite("max_depenetration_speed", &StepOptions::max_depenetration_speed, "m/s")
      .def("validate", &StepOptions::Validate, "Raises ValueError naming the field and its value.");

  py::enum_<SimCode>(m, "SimCode")
      .value("OK", SimCode::kOk)
      .value("NON_FINITE", SimCode::kNonFinite)
      .value("DIVERGED", SimCode::kDiverged)
      .value("SINGULAR", SimCode::kSingular);
  py::class_<SimStatus>(m, "SimStatus", "Why a simulation stopped: a code, the step and body, and a message.")
      .def_readonly("code", &SimStatus::code)
      .def_readonly("step", &SimStatus::step)
      .def_readonly("body", &SimStatus::body)
      .def_readonly("message", &SimStatus::message)
      .def_property_readonly("ok", &SimStatus::ok)
      .def("__repr__",
           [](const SimStatus& s) { return s.ok() ? std::string("SimStatus(ok)") : "SimStatus(" + s.message + ")"; });
}

void BindCantilever(py::module_& m) {
  py::class_<CantileverRun>(m, "CantileverRun",
                            "The Appendix experiment's settings (cable/cantilever.h). Keyword arguments set fields.")
      .def(py::init([](const py::kwargs& kwargs) {
        auto r = std::make_unique<CantileverRun>();
        SetFields(py::cast(r.get(), py::return_value_policy::reference), kwargs, "CantileverRun");
        return r;
      }))
      .def_readwrite("length", &CantileverRun::length, "m, free length (a multiple of the pitch)")
      .def_readwrite("tip_load", &CantileverRun::tip_load, "N, downwards, at the free end")
      .def_readwrite("gravity", &CantileverRun::gravity, "m/s^2")
      .def_readwrite("max_time", &CantileverRun::max_time, "s, simulated time allowed to settle")
      .def_readwrite("speed_tol", &CantileverRun::speed_tol, "m/s, settled when every body is slower")
      .def_readwrite("step", &CantileverRun::step, "StepOptions of the settling run");

  py::class_<CantileverResult>(m, "CantileverResult", "The settled cantilever and its elastica reference (m, s).")
      .def_readonly("sub_segments", &CantileverResult::sub_segments)
      .def_readonly("tip_drop", &CantileverResult::tip_drop, "m, positive downwards")
      .def_readonly("tip_reach", &CantileverResult::tip_reach, "m, horizontal distance from the clamp face")
      .def_readonly("reference_drop", &CantileverResult::reference_drop, "m, inextensible elastica")
      .def_readonly("reference_reach", &CantileverResult::reference_reach, "m")
      .def_readonly("settled", &CantileverResult::settled)
      .def_readonly("settle_time", &CantileverResult::settle_time, "s, simulated")
      .def_readonly("status", &CantileverResult::status);

  m.def(
      "run_cantilever",
      [](const CableProperties& props, const CantileverRun& run) {
        py::gil_scoped_release release;
        return RunCantilever(props, run);
      },
      py::arg("properties"), py::arg("run"),
      "Settles a horizontally clamped cable (cable/cantilever.h, RunCantilever). Raises ValueError naming the "
      "field and value for bad input; a failed simulation is a result whose status is not ok.");

  py::class_<ElasticaSolution>(m, "ElasticaSolution")
      .def_readonly("tip_drop", &ElasticaSolution::tip_drop, "m, positive downwards")
      .def_readonly("tip_reach", &ElasticaSolution::tip_reach, "m")
      .def_readonly("clamp_moment", &ElasticaSolution::clamp_moment, "N m");
  m.def("solve_cantilever_elastica", &SolveCantileverElastica, py::arg("length"), py::arg("ei"),
        py::arg("weight_per_length"), py::arg("tip_load") = 0.0,
        "The inextensible planar elastica of a clamped cantilever (cable/elastica.h): length [m], EI [N m^2], "
        "weight per length [N/m], tip load [N].");
}

}  // namespace
}  // namespace cablepath::python

PYBIND11_MODULE(_cablepath, m) {
  namespace cp = cablepath::python;
  m.doc() = "cablepath: the cable solver, scenarios, simulate and optimize (docs/PYTHON.md)";
  m.attr("__version__") = CABLEPATH_VERSION;
  cp::BindProperties(m);
  cp::BindCantilever(m);
  cp::BindCable(m);
  cp::BindStudy(m);
}

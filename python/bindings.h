// cablepath python: the module's parts, one per file, and the conversions between NumPy arrays and
// the solver's types that they share.
//
// Poses cross the boundary as rows [x, y, z, qw, qx, qy, qz]: position in m, orientation as a
// unit quaternion (w first, as in snapshots.csv), one row per body or guide.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/math.h"

namespace cablepath::python {

namespace py = pybind11;

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Quaternions whose norm is farther than this from 1 are refused (they are used as given, not
// normalised, so that the same numbers give the same bits as in C++).
constexpr double kUnitQuaternionTolerance = 1e-9;

// Poses from an (n, 7) array. `what` names the argument in errors; `rows` >= 0 requires that
// many rows. Throws std::invalid_argument (ValueError) naming the argument, row and value.
inline std::vector<Pose> PosesFromArray(const DoubleArray& a, const std::string& what, int rows = -1) {
  if (a.ndim() != 2 || a.shape(1) != 7) {
    std::ostringstream os;
    os << what << ": expected an array of shape (n, 7) (rows x, y, z [m], qw, qx, qy, qz), got shape (";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) os << (d ? ", " : "") << a.shape(d);
    os << ")";
    throw std::invalid_argument(os.str());
  }
  if (rows >= 0 && a.shape(0) != rows)
    throw std::invalid_argument(what + ": expected " + std::to_string(rows) + " rows, got " +
                                std::to_string(a.shape(0)));
  const auto v = a.unchecked<2>();
  std::vector<Pose> poses(static_cast<size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    for (py::ssize_t c = 0; c < 7; ++c)
      if (!std::isfinite(v(i, c))) {
        std::ostringstream os;
        os << what << " row " << i << " column " << c << ": not finite: " << v(i, c);
        throw std::invalid_argument(os.str());
      }
    Pose& X = poses[static_cast<size_t>(i)];
    X.p = Vec3(v(i, 0), v(i, 1), v(i, 2));
    X.q = Quat(v(i, 3), v(i, 4), v(i, 5), v(i, 6));
    if (std::abs(X.q.norm() - 1.0) > kUnitQuaternionTolerance) {
      std::ostringstream os;
      os.precision(17);
      os << what << " row " << i << ": quaternion (" << v(i, 3) << ", " << v(i, 4) << ", " << v(i, 5) << ", " << v(i, 6)
         << ") has norm " << X.q.norm() << ", expected 1";
      throw std::invalid_argument(os.str());
    }
  }
  return poses;
}

// An (n, 7) array of the poses `poses[index[k]]` (or of every pose when `index` is empty).
inline DoubleArray ArrayFromPoses(const std::vector<Pose>& poses, const std::vector<int>& index = {}) {
  const py::ssize_t n = static_cast<py::ssize_t>(index.empty() ? poses.size() : index.size());
  DoubleArray a({n, py::ssize_t{7}});
  auto v = a.mutable_unchecked<2>();
  for (py::ssize_t k = 0; k < n; ++k) {
    const Pose& X = poses[index.empty() ? static_cast<size_t>(k) : static_cast<size_t>(index[k])];
    v(k, 0) = X.p.x();
    v(k, 1) = X.p.y();
    v(k, 2) = X.p.z();
    v(k, 3) = X.q.w();
    v(k, 4) = X.q.x();
    v(k, 5) = X.q.y();
    v(k, 6) = X.q.z();
  }
  return a;
}

// A 3-vector from a sequence or array of 3 finite numbers. Throws std::invalid_argument naming
// `what` and the value.
inline Vec3 Vec3FromArray(const DoubleArray& a, const std::string& what) {
  if (a.ndim() != 1 || a.shape(0) != 3)
    throw std::invalid_argument(what + ": expected 3 numbers, got an array of " + std::to_string(a.size()));
  const auto v = a.unchecked<1>();
  for (py::ssize_t c = 0; c < 3; ++c)
    if (!std::isfinite(v(c))) {
      std::ostringstream os;
      os << what << "[" << c << "]: not finite: " << v(c);
      throw std::invalid_argument(os.str());
    }
  return Vec3(v(0), v(1), v(2));
}

inline DoubleArray ArrayFromVec3(const Vec3& x) {
  DoubleArray a(py::ssize_t{3});
  auto v = a.mutable_unchecked<1>();
  for (py::ssize_t c = 0; c < 3; ++c) v(c) = x[c];
  return a;
}

// Sets the attributes named by `kwargs` on `self` (a bound struct), refusing unknown names
// with a TypeError that names the type and the key.
inline void SetFields(py::object self, const py::kwargs& kwargs, const char* type) {
  for (const auto& item : kwargs) {
    const std::string key = py::str(item.first);
    if (key.rfind("_", 0) == 0 || !py::hasattr(self, key.c_str()))
      throw py::type_error(std::string(type) + ": no field '" + key + "'");
    py::setattr(self, key.c_str(), item.second);
  }
}

// The module's parts: the cable model and its cantilever (module.cpp), a cable between guides
// stepped from Python (cable_binding.cpp: the only file that touches the engine's state and
// workspace), and scenarios with `simulate` and `optimize` (study_binding.cpp).
void BindCable(py::module_& m);
void BindStudy(py::module_& m);

}  // namespace cablepath::python

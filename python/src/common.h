#pragma once
// Shared helpers of the `fungraph` Python bindings (docs/python.md): numpy arrays over library
// memory, numpy input checks, JSON <-> Python objects and configs from Python values.
//
// Arrays leave without copies where the layout allows: a view over memory owned by a bound
// object keeps that object alive (its numpy `base`), and a vector a function returns is moved
// into a capsule the array owns. Arrays that come in are copied into the library's own types.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "fungraph/core/options.h"

namespace fungraph::python {

namespace py = pybind11;

static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double), "Vector3d must be 3 packed doubles");

// Moves `value` to the heap under a capsule that deletes it: the owner of an array over it.
template <class T>
py::capsule CapsuleOwning(T&& value) {
  using Held = std::decay_t<T>;
  auto* held = new Held(std::forward<T>(value));
  return py::capsule(held, [](void* p) { delete static_cast<Held*>(p); });
}

// 1-D array over `values`, owned by `owner` (a bound object holding the vector).
template <class T>
py::array_t<T> VectorView(const std::vector<T>& values, py::handle owner) {
  return py::array_t<T>({static_cast<py::ssize_t>(values.size())}, {sizeof(T)}, values.data(),
                        owner);
}

// 1-D array that takes over `values` (no copy).
template <class T>
py::array_t<T> VectorArray(std::vector<T>&& values) {
  auto* held = new std::vector<T>(std::move(values));
  py::capsule owner(held, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return VectorView(*held, owner);
}

// N x 3 float64 array over positions owned by `owner`.
py::array_t<double> PointsView(const std::vector<Eigen::Vector3d>& points, py::handle owner);
// N x 3 float64 array that takes over `points` (no copy).
py::array_t<double> PointsArray(std::vector<Eigen::Vector3d>&& points);
// 4 x 4 float64 array (a copy: Eigen stores it column-major) of a rigid transform.
py::array_t<double> MatrixArray(const Eigen::Matrix4d& m);

// Positions from anything numpy reads as N x 3 numbers; throws a kBadInput Error naming `what`
// and the shape otherwise.
std::vector<Eigen::Vector3d> PointsFromArray(py::handle array, const std::string& what);
// Non-negative integers < 2^32 from a 1-D integer array (or sequence); throws kBadInput naming
// `what` for another dtype, shape or a value out of range.
std::vector<uint32_t> IndicesFromArray(py::handle array, const std::string& what);

// Python objects (dict, list, str, numbers, bool, None) <-> JSON, through the json module.
py::object JsonToPython(const nlohmann::json& j);
nlohmann::json PythonToJson(py::handle obj);

// A library Config from a Python value: None (defaults), a path to a JSON config file, or a dict
// of option groups; `overrides` are "group.key=value" strings as for --set.
Config ConfigFrom(py::handle config, const std::vector<std::string>& overrides);

// The binding halves: data (scenes, frames, graphs, COCO; module.cpp) and jobs (scorers, the
// builder, the grounder, the folder commands; bind_jobs.cpp).
void BindJobs(py::module_& m);

}  // namespace fungraph::python

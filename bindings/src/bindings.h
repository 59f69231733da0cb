// Shared helpers of the pybind11 module vo2sim._core.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "vo2sim/InvalidParameter.h"
#include "vo2sim/Tsianos2012Muscle.h"

#include "header_docs.h"  // generated from the public headers (bindings/src/header_docs.py)

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace vo2sim_py {

/// A public header's documentation of a field, "Class::member" (nested classes joined by "::"),
/// as the header writes it: the docstring of the field's binding, so that the two cannot say
/// different things. A binding that names a field its header does not document fails when the
/// module is imported, naming the field.
inline const char* headerDoc(const char* name) {
    for (const auto& entry : header_docs::kEntries)
        if (std::strcmp(entry.name, name) == 0) return entry.doc;
    throw std::logic_error(std::string("vo2sim._core: the public headers document no field ") + name);
}
/// headerDoc of `cls::member`, written as the C++ names them: VO2SIM_DOC(MuscleTrajectory, time).
#define VO2SIM_DOC(cls, member) ::vo2sim_py::headerDoc(#cls "::" #member)
/// A field's member pointer and its header's documentation, from one name:
/// .def_readonly("time_s", VO2SIM_FIELD(MuscleTrajectory, time)).
#define VO2SIM_FIELD(cls, member) &cls::member, VO2SIM_DOC(cls, member)

namespace py = pybind11;

/// The names of the fields bound on class `cls` (its instance properties, in the order they were
/// bound; static properties and methods left out).
inline std::vector<std::string> boundFieldNames(const py::handle& cls) {
    const py::object property = py::module_::import("builtins").attr("property");
    std::vector<std::string> names;
    for (const auto& item : cls.attr("__dict__").attr("items")()) {
        const py::tuple kv = py::reinterpret_borrow<py::tuple>(item);
        if (py::type::of(kv[1]).is(property)) names.push_back(kv[0].cast<std::string>());
    }
    return names;
}

/// {field: value} of a bound object, every field of its class (boundFieldNames).
inline py::dict boundFields(const py::object& self) {
    py::dict d;
    for (const std::string& name : boundFieldNames(py::type::of(self))) d[name.c_str()] = self.attr(name.c_str());
    return d;
}

/// "Class(field=value, ...)" of a bound object.
inline std::string boundFieldsRepr(const py::object& self, const std::string& className) {
    std::string out = className + "(";
    bool first = true;
    for (const auto& kv : boundFields(self)) {
        out += (first ? "" : ", ") + kv.first.cast<std::string>() + "=" + py::repr(kv.second).cast<std::string>();
        first = false;
    }
    return out + ")";
}
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

inline Array toArray(const std::vector<double>& v) {
    Array a(v.size());
    std::copy(v.begin(), v.end(), a.mutable_data());
    return a;
}

inline std::vector<double> toVector(const Array& a, const char* name) {
    if (a.ndim() != 1)
        throw vo2sim::InvalidParameter("vo2sim", std::string(name) + " dimensions", double(a.ndim()),
                                       "must be a 1-D array");
    return std::vector<double>(a.data(), a.data() + a.size());
}

/// An integrator's counts under the names both results use (solver_stats, integrator_statistics).
inline py::dict integratorStatistics(long steps, long rhsEvaluations, long jacobianEvaluations, long restarts) {
    py::dict stats;
    stats["steps"] = steps;
    stats["rhs_evaluations"] = rhsEvaluations;
    stats["jacobian_evaluations"] = jacobianEvaluations;
    stats["restarts"] = restarts;
    return stats;
}

void bindMuscle(py::module_& m);
void bindKnee(py::module_& m);
void bindTask(py::module_& m);
void bindEnergetics(py::module_& m);

}  // namespace vo2sim_py

// pybind11 module vo2sim._core: the C++ library for Python. The Python package (vo2sim.*) wraps
// it in NumPy- and dataclass-friendly functions; this layer stays thin.
#include "bindings.h"

#include "vo2sim/BuiltinData.h"
#include "vo2sim/DataFileError.h"
#include "vo2sim/IntegrationFailure.h"
#include "vo2sim/InvalidParameter.h"

#include <cstring>

using namespace vo2sim;
using namespace vo2sim_py;

PYBIND11_MODULE(_core, m) {
    m.doc() = "vo2sim C++ core: the Tsianos 2012 / Virtual Muscle 4 energetic muscle";

    // Exception types live as long as the interpreter; handles are leaked on purpose.
    static PyObject* base = py::exception<Exception>(m, "Vo2simError", PyExc_RuntimeError).release().ptr();
    static PyObject* invalid =
        py::exception<InvalidParameter>(m, "InvalidParameterError", PyExc_ValueError).release().ptr();
    static PyObject* dataError =
        py::exception<DataFileError>(m, "DataFileError", PyExc_ValueError).release().ptr();
    static PyObject* integration =
        py::exception<IntegrationFailure>(m, "IntegrationError", base).release().ptr();
    py::register_exception_translator([](std::exception_ptr p) {
        // A message is decoded with replacement: a byte that is not UTF-8 (from a file name, say)
        // must not turn the error into a UnicodeDecodeError that hides it.
        auto text = [](const char* what) {
            return py::reinterpret_steal<py::str>(PyUnicode_DecodeUTF8(what, Py_ssize_t(std::strlen(what)), "replace"));
        };
        auto raise = [&text](PyObject* type, const char* what, auto&& setAttributes) {
            py::object exc = py::reinterpret_borrow<py::object>(type)(text(what));
            setAttributes(exc);
            PyErr_SetObject(type, exc.ptr());
        };
        try {
            if (p) std::rethrow_exception(p);
        } catch (const IntegrationFailure& e) {
            raise(integration, e.what(), [&](py::object& x) {
                x.attr("time_s") = e.getTime();
                x.attr("state") = toArray(e.getState());
                x.attr("state_names") = e.getStateNames();
            });
        } catch (const InvalidParameter& e) {
            raise(invalid, e.what(), [&](py::object& x) {
                x.attr("parameter") = e.getParameterName();
                x.attr("value") = e.getValueText();
            });
        } catch (const DataFileError& e) {
            raise(dataError, e.what(), [&](py::object& x) {
                x.attr("file") = e.getFile();
                x.attr("key_path") = e.getKeyPath();
                x.attr("line") = e.getLine();
            });
        } catch (const Exception& e) {
            PyErr_SetObject(base, text(e.what()).ptr());
        }
    });

    bindMuscle(m);
    bindKnee(m);
    bindTask(m);
    bindEnergetics(m);
    m.def("builtin_data_file", &getBuiltinDataFile, py::arg("relative_path"),
          "Text of a data file of models/ compiled into the library (e.g. "
          "'excitations/typical_knee_extension.json'); DataFileError if there is none");
    m.attr("__version__") = VO2SIM_VERSION;
}

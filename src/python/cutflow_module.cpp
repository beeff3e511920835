// The `cutflow` Python module: the one-call API on numpy arrays (pybind11). Options take the
// CLI's names with underscores (iters=50, stop_tol=1e-4, no_flatten=True); bad ones raise
// ValueError with the library's message. The flow runs with the GIL released.

#include "cutflow/core/errors.h"
#include "cutflow/cutflow.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <functional>
#include <map>
#include <type_traits>

namespace py = pybind11;
using namespace cutflow;

namespace {

py::object json_loads(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

double as_double(const py::handle& v, const std::string& name) {
  try {
    return v.cast<double>();
  } catch (const py::cast_error&) {
    throw py::value_error(name + " expects a number");
  }
}

// CLI name (dashes as underscores) → Options field. Every flag of `cutflow flow` but -o, --quiet
// and --help has an entry; test_cutflow.py compares this table with `cutflow flow --help`.
using Setter = std::function<void(Options&, const py::handle&)>;

template <class T>
Setter field(T Options::*member, const char* name) {
  return [member, name](Options& o, const py::handle& v) {
    if constexpr (std::is_same_v<T, double> || std::is_same_v<T, std::optional<double>>)
      o.*member = as_double(v, name);
    else if constexpr (std::is_same_v<T, std::vector<std::string>>)  // one value or a list
      o.*member = py::isinstance<py::str>(v) ? T{v.cast<std::string>()} : v.cast<T>();
    else  // std::optional<int> is set from an int
      o.*member = v.cast<std::conditional_t<std::is_same_v<T, std::optional<int>>, int, T>>();
  };
}

template <class T>
Setter pattern(T Options::Pattern::*member, const char* name) {
  return [member, name](Options& o, const py::handle& v) {
    if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::optional<double>>)
      o.pattern.*member = as_double(v, name);
    else
      o.pattern.*member = v.cast<T>();
  };
}

const std::map<std::string, Setter>& setters() {
  static const std::map<std::string, Setter> table = {
      {"init", field(&Options::init, "init")},
      {"energy", field(&Options::energy, "energy")},
      {"length", field(&Options::length_weight, "length")},
      {"max_distortion", field(&Options::max_distortion, "max_distortion")},
      {"tau", field(&Options::time_step, "tau")},
      {"iters", field(&Options::max_iterations, "iters")},
      {"max_move", field(&Options::max_move, "max_move")},
      {"step", field(&Options::step_control, "step")},
      {"stop_tol", field(&Options::stop_tolerance, "stop_tol")},
      {"smooth_velocity", field(&Options::velocity_smoothing, "smooth_velocity")},
      {"band", field(&Options::redistance_band, "band")},
      {"density", field(&Options::density, "density")},
      {"length_schedule", field(&Options::length_schedule, "length_schedule")},
      {"min_edge_move", field(&Options::min_edge_move, "min_edge_move")},
      {"nucleate", field(&Options::nucleation, "nucleate")},
      {"one_sided", field(&Options::one_sided, "one_sided")},
      {"target_area", field(&Options::target_area, "target_area")},
      {"area_weight", field(&Options::area_weight, "area_weight")},
      {"penalty", field(&Options::penalty, "penalty")},
      {"penalty_form", field(&Options::penalty_form, "penalty_form")},
      {"hide_from", field(&Options::hide_from, "hide_from")},  // "X,Y,Z", "views:K" or a list
      {"hide_weight", field(&Options::hide_weight, "hide_weight")},
      {"symmetry", field(&Options::symmetry, "symmetry")},
      {"symmetry_tolerance", field(&Options::symmetry_tolerance, "symmetry_tolerance")},
      {"threads", field(&Options::threads, "threads")},
      {"remesh",  // "auto" | "none" | "adaptive[:TOL]" | a number (uniform)
       [](Options& o, const py::handle& v) {
         o.preprocessing.remesh =
             py::isinstance<py::str>(v)
                 ? v.cast<std::string>()
                 : py::str(py::float_(as_double(v, "remesh"))).cast<std::string>();
       }},
      {"remesh_size",  // (MIN, MAX)
       [](Options& o, const py::handle& v) {
         o.preprocessing.remesh_size = v.cast<std::array<double, 2>>();
       }},
      {"feature_angle",
       [](Options& o, const py::handle& v) {
         o.preprocessing.feature_angle = as_double(v, "feature_angle");
       }},
      {"output_on", field(&Options::output_on, "output_on")},
      {"refine_curvature",
       [](Options& o, const py::handle& v) {
         o.preprocessing.refine_curvature = as_double(v, "refine_curvature");
       }},
      {"no_flatten", [](Options& o, const py::handle& v) { o.flatten = !v.cast<bool>(); }},
      {"units", pattern(&Options::Pattern::units, "units")},
      {"sheet", pattern(&Options::Pattern::sheet, "sheet")},
      {"svg_scale", pattern(&Options::Pattern::svg_scale, "svg_scale")},
      {"seam_allowance", pattern(&Options::Pattern::seam_allowance, "seam_allowance")},
      {"uv", field(&Options::uv, "uv")},
      {"atlas_resolution", field(&Options::atlas_resolution, "atlas_resolution")},
      {"padding", field(&Options::atlas_padding, "padding")},
      {"map", field(&Options::map, "map")},
      {"glue", field(&Options::glue, "glue")},
  };
  return table;
}

// kwargs → validated Options, and the optional `progress` callback.
Options parse_options(const py::kwargs& kwargs, py::object& progress) {
  Options o;
  for (const auto& [key, value] : kwargs) {
    const std::string name = key.cast<std::string>();
    if (name == "progress") {
      progress = py::reinterpret_borrow<py::object>(value);
      continue;
    }
    const auto it = setters().find(name);
    if (it == setters().end()) throw py::value_error("unknown option '" + name + "'");
    try {
      it->second(o, value);
    } catch (const py::cast_error&) {
      throw py::value_error(name + ": wrong type");
    }
  }
  validate(o);  // ArgumentError → ValueError
  return o;
}

// Runs `body` without the GIL; `progress(dict)` is called with it held, and a False stops the flow.
template <class Body>
Result run(py::object progress, Body body) {
  py::object error;  // an exception raised by the callback, re-raised after the flow
  IterationCallback cb;
  if (!progress.is_none())
    cb = [&](const Iteration& it) {
      py::gil_scoped_acquire gil;
      try {
        const py::object keep = progress(json_loads(it.json));
        return keep.is_none() || keep.cast<bool>();
      } catch (py::error_already_set& e) {
        error = py::reinterpret_borrow<py::object>(e.value());
        return false;
      }
    };
  Result r;
  {
    py::gil_scoped_release nogil;
    r = body(cb);
  }
  if (error)
    PyErr_SetObject(reinterpret_cast<PyObject*>(Py_TYPE(error.ptr())), error.ptr()),
        throw py::error_already_set();
  return r;
}

}  // namespace

PYBIND11_MODULE(cutflow, m) {
  m.doc() =
      "Variational surface cutting (Sharp & Crane 2018): cut a mesh so it flattens with little "
      "distortion.";
  static py::exception<Error> base(m, "Error", PyExc_RuntimeError);
  static py::exception<InvalidInputError> invalid(m, "InvalidInputError", base.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ArgumentError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const IoError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const InvalidInputError& e) {
      PyErr_SetString(invalid.ptr(), e.what());
    } catch (const Error& e) {
      PyErr_SetString(base.ptr(), e.what());
    }
  });

  m.def(
      "option_names",
      [] {
        std::vector<std::string> names;
        for (const auto& entry : setters()) names.push_back(entry.first);
        return names;
      },
      "The option names cut() and cut_file() accept (the CLI's flags, dashes as underscores).");

  py::class_<Result>(m, "Result", "What a run produced (lengths and positions in input units).")
      .def_readonly("status", &Result::status, "ok | warning | interrupted")
      .def_readonly("stop_reason", &Result::stop_reason)
      .def_property_readonly("warnings",
                             [](const Result& r) {
                               std::vector<std::string> all = r.input_warnings;
                               all.insert(all.end(), r.warnings.begin(), r.warnings.end());
                               all.insert(all.end(), r.notes.begin(), r.notes.end());
                               return all;
                             })
      .def_property_readonly(
          "vertices", [](const Result& r) -> const Eigen::MatrixX3d& { return r.cut.tm.V; },
          py::return_value_policy::reference_internal, "#V×3 float64: the cut mesh")
      .def_property_readonly(
          "faces", [](const Result& r) -> const Eigen::MatrixX3i& { return r.cut.tm.F; },
          py::return_value_policy::reference_internal, "#F×3 int32: the cut mesh")
      .def_property_readonly(
          "uv",
          [](const Result& r) -> Eigen::MatrixXd {
            return r.flattening ? r.flattening->corner_uv : Eigen::MatrixXd(0, 2);
          },
          "#uv×2 float64: a UV per face corner (empty without flattening)")
      .def_property_readonly(
          "uv_faces",
          [](const Result& r) {
            const int nf = r.flattening ? r.cut.tm.num_faces() : 0;
            Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> f(nf, 3);
            for (int i = 0; i < nf; ++i) f.row(i) << 3 * i, 3 * i + 1, 3 * i + 2;
            return f;
          },
          "#F×3 int32 rows of uv, corner by corner as faces")
      .def_property_readonly(
          "chart_of_face",
          [](const Result& r) {
            std::vector<int> c = r.flattening ? r.flattening->face_chart
                                              : std::vector<int>(r.cut.tm.num_faces(), -1);
            return py::array_t<int>(static_cast<py::ssize_t>(c.size()), c.data());
          },
          "#F int32: chart of each face (−1: not flattened)")
      .def_property_readonly(
          "cut_polylines", [](const Result& r) { return r.cut_polylines; },
          "list of k×3 float64 arrays (a closed loop repeats its first point)")
      .def_property_readonly(
          "metrics",
          [](const Result& r) {
            const py::object report = json_loads(report_json(r));
            return py::object(report["final"]);
          },
          "dict: the report's final metrics (charts among them)")
      .def_property_readonly(
          "report", [](const Result& r) { return json_loads(report_json(r)); },
          "dict, identical to report.json")
      .def(
          "write",
          [](Result& r, const std::string& dir) {
            py::gil_scoped_release nogil;
            write_outputs(r, dir);
          },
          py::arg("dir"),
          "Writes report.json, cut.obj, cut_mesh.obj, fields.ply, pattern.svg, ...");

  m.def(
      "load_mesh",
      [](const std::string& path) {
        const LoadResult loaded = load_mesh(path);
        const TriangleMesh tm = to_triangle_mesh(loaded.mesh);
        return py::make_tuple(tm.V, tm.F, json_loads(loaded.report.to_json()));
      },
      py::arg("path"), "Loads and repairs a mesh: (V #V×3 float64, F #F×3 int32, info dict).");
  m.def(
      "cut",
      [](const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const py::kwargs& kwargs) {
        py::object progress = py::none();
        const Options o = parse_options(kwargs, progress);
        return run(progress,
                   [&](const IterationCallback& cb) { return cutflow::cut(V, F, o, cb); });
      },
      py::arg("V"), py::arg("F"),
      "Cuts and flattens a mesh (V #V×3, F #F×3). Options as the CLI's, e.g. init='normals:8', "
      "energy='hencky', iters=50; progress=callable(dict) -> False stops.");
  m.def(
      "cut_file",
      [](const std::string& path, const py::kwargs& kwargs) {
        py::object progress = py::none();
        const Options o = parse_options(kwargs, progress);
        return run(progress,
                   [&](const IterationCallback& cb) { return cutflow::cut_file(path, o, cb); });
      },
      py::arg("path"), "Loads (with repairs), cuts and flattens a mesh file; options as cut().");
}

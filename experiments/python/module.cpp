// The Python module `testbed`: thin bindings over the C++ API, so that a
// notebook renders and gets numpy arrays (README, "Python").
//
//   import testbed
//   r = testbed.render("scene4", integrator="pt", spp=64, width=160, height=120)
//   r.image  # float32, height x width
//
// Rendering goes through runJob, the CLI's path (experiments/job.h): the same
// inputs give the same bits as `testbed --out`, and r.stats is the JSON
// sidecar the CLI writes. Images leave C++ without a copy: the vector the job
// returns is moved into the numpy array's owner. The GIL is released while
// rendering; after every pass the driver's callback takes it briefly to run
// Python's signal handlers (Ctrl-C stops at the end of the pass, as in the
// CLI, then raises KeyboardInterrupt) and the progress callable.
#include <pybind11/eval.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <future>
#include <optional>
#include <thread>

#include "core/input/image_io.h"
#include "core/input/parser.h"
#include "core/render/params.h"
#include "experiments/harness.h"
#include "experiments/job.h"
#include "integrators/registry.h"

namespace py = pybind11;
using namespace pybind11::literals;

namespace {

// A height x width float32 array that owns `pixels` (moved, not copied).
py::array_t<float> toArray(std::vector<float>&& pixels, int width, int height) {
    auto* owned = new std::vector<float>(std::move(pixels));
    py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<float>*>(p); });
    return py::array_t<float>({py::ssize_t(height), py::ssize_t(width)},
                              {py::ssize_t(width * sizeof(float)), py::ssize_t(sizeof(float))}, owned->data(), owner);
}

using FloatImage = py::array_t<float, py::array::c_style | py::array::forcecast>;

FloatImage asImage(const py::handle& a, const char* what) {
    FloatImage img = FloatImage::ensure(a);
    if (!img || img.ndim() != 2) throw py::value_error(std::string(what) + ": expected a 2-D array (height x width)");
    return img;
}

struct PyScene {
    std::shared_ptr<const tb::LoadedScene> s;
};

py::tuple vec3(tb::Vec3 v) { return py::make_tuple(v.x, v.y, v.z); }

tb::Vec3 toVec3(const py::handle& h, const char* what) {
    const auto v = h.cast<std::vector<float>>();
    if (v.size() != 3) throw py::value_error(std::string("camera ") + what + ": expected 3 numbers");
    return {v[0], v[1], v[2]};
}

// A dict with keys lookfrom, lookat, vup, vfov (any subset), or an object with those attributes.
tb::CameraParams cameraOf(const py::handle& cam) {
    tb::CameraParams c;
    if (cam.is_none()) return c;
    static const char* keys[] = {"lookfrom", "lookat", "vup", "vfov"};
    auto get = [&](const char* k) -> py::object {
        if (py::isinstance<py::dict>(cam)) {
            py::dict d = py::reinterpret_borrow<py::dict>(cam);
            return d.contains(k) ? py::object(d[k]) : py::object(py::none());
        }
        return py::getattr(cam, k, py::none());
    };
    if (py::isinstance<py::dict>(cam))
        for (auto [k, v] : py::reinterpret_borrow<py::dict>(cam)) {
            const auto key = py::str(k).cast<std::string>();
            if (key != "lookfrom" && key != "lookat" && key != "vup" && key != "vfov")
                throw py::value_error("camera: unknown key '" + key + "' (valid: lookfrom, lookat, vup, vfov)");
        }
    if (auto v = get(keys[0]); !v.is_none()) c.lookfrom = toVec3(v, keys[0]);
    if (auto v = get(keys[1]); !v.is_none()) c.lookat = toVec3(v, keys[1]);
    if (auto v = get(keys[2]); !v.is_none()) c.vup = toVec3(v, keys[2]);
    if (auto v = get(keys[3]); !v.is_none()) c.vfovDeg = v.cast<float>();
    return c;
}

// {"nee": False, "rr_depth": 4} or ["nee=false", ...] -> the CLI's key=value strings.
std::vector<std::string> paramsOf(const py::handle& params) {
    std::vector<std::string> kv;
    if (params.is_none()) return kv;
    if (py::isinstance<py::dict>(params)) {
        for (auto [k, v] : py::reinterpret_borrow<py::dict>(params)) {
            std::string value = py::isinstance<py::bool_>(v) ? (v.cast<bool>() ? "true" : "false") : py::str(v).cast<std::string>();
            kv.push_back(py::str(k).cast<std::string>() + "=" + value);
        }
        return kv;
    }
    return params.cast<std::vector<std::string>>();
}

struct PyResult {
    py::object image, layers, stats, error;
};

py::object jsonLoads(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

// progress=True: a one-line bar on sys.stderr (a notebook shows it, unlike C's stderr).
py::object progressBar() {
    py::dict scope;
    py::exec(R"(
import sys
def bar(done, spp, elapsed, limit=None):
    f = min(1.0, done / spp) if spp else (min(1.0, elapsed / limit) if limit else 0.0)
    n = int(30 * f)
    sys.stderr.write(f"\r[{'#' * n}{'.' * (30 - n)}] {done} spp, {elapsed:.1f} s")
    sys.stderr.flush()
)", scope);
    return scope["bar"];
}

PyResult render(const py::object& scene, const std::string& integrator, std::optional<int> spp, std::optional<double> time,
                int width, int height, int maxBounces, uint64_t seed, const std::string& sampler, int threads,
                const py::object& camera, const py::object& params, const py::object& reference, const py::object& progress,
                const std::optional<std::string>& out) {
    tb::JobSpec spec;
    if (py::isinstance<PyScene>(scene)) {
        spec.loaded = scene.cast<const PyScene&>().s;
        spec.scene = spec.loaded->path;
    } else {
        spec.scene = py::str(py::module_::import("os").attr("fspath")(scene)).cast<std::string>();
    }
    spec.integrator = integrator;
    spec.params = paramsOf(params);
    spec.width = width, spec.height = height;
    spec.maxBounces = maxBounces;
    spec.seed = seed;
    spec.camera = cameraOf(camera);
    spec.render.timeLimit = time.value_or(0);
    spec.render.spp = spp.value_or(time ? 0 : 16);  // as the CLI: --time alone lets time decide
    spec.render.threads = threads;
    spec.render.sampler = tb::parseSamplerKind(sampler);
    spec.out = out.value_or("");
    tb::checkCliRanges(spec);

    FloatImage ref;  // kept alive while the job reads it
    if (!reference.is_none()) {
        if (py::isinstance<py::str>(reference) || py::hasattr(reference, "__fspath__")) {
            spec.reference = py::str(py::module_::import("os").attr("fspath")(reference)).cast<std::string>();
        } else {
            ref = asImage(reference, "reference");
            if (ref.shape(0) != height || ref.shape(1) != width)
                throw py::value_error("reference: array is " + std::to_string(ref.shape(0)) + "x" + std::to_string(ref.shape(1)) +
                                      " (height x width), expected " + std::to_string(height) + "x" + std::to_string(width));
            spec.referencePixels = {ref.data(), size_t(ref.size())};
        }
    }
    spec.commandLine = "python: testbed.render(" + py::repr(scene).cast<std::string>() + ", integrator=" +
                       py::repr(py::str(integrator)).cast<std::string>() + ", spp=" + std::to_string(spec.render.spp) +
                       ", time=" + (time ? std::to_string(*time) : "None") + ", width=" + std::to_string(width) +
                       ", height=" + std::to_string(height) + ", max_bounces=" + std::to_string(maxBounces) +
                       ", seed=" + std::to_string(seed) + ", sampler='" + sampler + "', threads=" + std::to_string(threads) +
                       ", camera=" + py::repr(camera).cast<std::string>() + ", params=" + py::repr(params).cast<std::string>() + ")";

    py::object report = progress;
    if (py::isinstance<py::bool_>(progress)) {
        report = progress.cast<bool>() ? progressBar() : py::none();
        if (!report.is_none() && time) report = py::cpp_function([bar = report, limit = *time](int64_t d, py::object s, double e) {
            return bar(d, s, e, limit);
        });
    }
    std::atomic<bool> cancel{false};
    std::optional<py::error_already_set> pending;  // KeyboardInterrupt, or what the progress callable raised
    spec.render.cancel = &cancel;
    spec.onPass = [&](const tb::Film&, int64_t passes, double seconds) {
        py::gil_scoped_acquire gil;
        if (pending) return;
        try {
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            if (!report.is_none()) report(passes, spec.render.spp ? py::object(py::int_(spec.render.spp)) : py::object(py::none()), seconds);
        } catch (py::error_already_set& e) {
            pending.emplace(std::move(e));
            cancel = true;
        }
    };
    std::optional<tb::JobResult> res;
    {
        py::gil_scoped_release nogil;
        res = tb::runJob(spec);
    }
    if (!report.is_none() && py::isinstance<py::bool_>(progress)) py::module_::import("sys").attr("stderr").attr("write")("\n");

    PyResult r;
    r.stats = jsonLoads(res->sidecarJson);
    r.image = toArray(std::move(res->image), width, height);
    py::dict layers;
    for (size_t l = 0; l < res->extraLayers.size(); ++l)
        layers[py::str(res->extraLayerNames[l])] = toArray(std::move(res->extraLayers[l]), width, height);
    r.layers = layers;
    r.error = r.stats.contains("reference") ? py::object(r.stats["reference"]) : py::object(py::none());
    if (pending) {
        // The passes done so far travel with the exception, as the CLI writes them on Ctrl-C.
        if (pending->value()) py::setattr(pending->value(), "result", py::cast(r));
        throw std::move(*pending);
    }
    return r;
}

py::list integrators() {
    py::list out;
    for (const auto& info : tb::integratorRegistry()) {
        py::list params;
        for (const auto& p : info.params) params.append(py::dict("name"_a = p.name, "default"_a = p.defaultValue, "help"_a = p.help));
        py::dict parts;  // kind -> {applies, switches: {key: values}, note}
        for (const auto& part : info.parts) {
            py::dict switches;
            for (const auto& c : part.choices) switches[py::str(c.key)] = c.values;
            parts[tb::partName(part.kind)] = py::dict("applies"_a = part.applies, "switches"_a = switches, "note"_a = part.note);
        }
        out.append(py::dict("name"_a = info.name, "summary"_a = info.summary, "reference"_a = info.reference,
                            "capabilities"_a = py::dict("media"_a = info.caps.media), "params"_a = params,
                            "parts"_a = parts, "out_of_tree"_a = info.outOfTree));
    }
    return out;
}

// runs.csv as a pandas DataFrame when pandas imports, else a list of dicts
// whose all-numeric columns are floats (as experiments/tbreport.py reads it).
py::object readRuns(const std::string& path) {
    try {
        return py::module_::import("pandas").attr("read_csv")(path);
    } catch (py::error_already_set& e) {
        if (!e.matches(PyExc_ImportError)) throw;
    }
    py::dict scope;
    py::exec(R"(
import csv
def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    def number(s):
        try:
            return float(s)
        except ValueError:
            return None
    numeric = [k for k in (rows[0] if rows else {}) if all(number(r[k]) is not None for r in rows)]
    for r in rows:
        for k in numeric:
            r[k] = float(r[k])
    return rows
)", scope);
    return scope["read"](path);
}

// The harness on a worker thread, the GIL released; this thread wakes every
// 50 ms to run Python's signal handlers, and on Ctrl-C sets the harness's
// cancel flag (it stops at the end of the pass under way, keeping finished runs).
template <class F>
int runHarness(tb::HarnessOptions& h, F&& body) {
    std::atomic<bool> cancel{false};
    std::string error;
    h.cancel = &cancel;
    h.error = &error;
    std::optional<py::error_already_set> pending;
    int status = 0;
    {
        py::gil_scoped_release nogil;
        auto done = std::async(std::launch::async, [&] { return body(h); });
        while (done.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
            py::gil_scoped_acquire gil;
            if (!pending && PyErr_CheckSignals() != 0) {
                pending.emplace();
                cancel = true;
            }
        }
        status = done.get();
    }
    if (pending) throw std::move(*pending);
    if (status == 130) {
        PyErr_SetNone(PyExc_KeyboardInterrupt);
        throw py::error_already_set();
    }
    if (status != 0) throw std::runtime_error(error.empty() ? "the experiment failed (see stderr)" : error);
    return status;
}

std::pair<int, int> shardOf(const py::object& shard) {
    if (shard.is_none()) return {1, 1};
    if (py::isinstance<py::str>(shard)) return tb::parseShard(shard.cast<std::string>());
    const auto [i, n] = shard.cast<std::pair<int, int>>();
    return tb::parseShard(std::to_string(i) + "/" + std::to_string(n));
}

py::object runExperiment(const py::object& config, bool quick, const py::object& shard, const py::object& out, bool quiet) {
    tb::HarnessOptions h;
    h.configPath = py::str(py::module_::import("os").attr("fspath")(config)).cast<std::string>();
    if (!out.is_none()) h.outDir = py::str(py::module_::import("os").attr("fspath")(out)).cast<std::string>();
    std::tie(h.shardIndex, h.shardCount) = shardOf(shard);
    h.quick = quick;
    h.quiet = quiet;
    if (!std::filesystem::is_regular_file(h.configPath)) throw py::value_error(h.configPath + ": no such config file");
    h.outDir = tb::experimentOutDir(h);
    runHarness(h, [](const tb::HarnessOptions& o) { return tb::runExperiment(o); });
    // A shard writes no runs.csv: its runs are merged with merge_results.
    return h.shardCount > 1 ? py::object(py::none()) : readRuns(h.outDir + "/runs.csv");
}

py::object mergeResults(const std::vector<std::string>& dirs, const std::string& out, bool quiet) {
    tb::HarnessOptions h;
    h.outDir = out;
    h.quiet = quiet;
    runHarness(h, [&](const tb::HarnessOptions& o) { return tb::mergeResults(dirs, out, o); });
    return readRuns(out + "/runs.csv");
}

py::tuple readExr(const std::filesystem::path& file, const std::string& channel) {
    const std::string path = file.string();
    tb::Image img;
    {
        py::gil_scoped_release nogil;
        img = channel == "Y" ? tb::readExr(path) : tb::readExrChannel(path, channel);
    }
    py::dict meta;
    for (const auto& [k, v] : img.metadata) meta[py::str(k)] = py::str(v);
    return py::make_tuple(toArray(std::move(img.pixels), img.width, img.height), meta);
}

void writeExr(const std::filesystem::path& path, const py::object& array, const py::object& metadata, const py::object& channels) {
    FloatImage a = asImage(array, "write_exr");
    tb::Image img{int(a.shape(1)), int(a.shape(0)), {a.data(), a.data() + a.size()}, {}};
    if (!metadata.is_none())
        for (auto [k, v] : metadata.cast<py::dict>())  // non-text values as JSON, as the sidecar's keys are in EXR headers
            img.metadata[py::str(k)] = py::isinstance<py::str>(v) ? v.cast<std::string>()
                                                                 : py::module_::import("json").attr("dumps")(v).cast<std::string>();
    std::vector<std::vector<float>> extra;
    std::vector<std::pair<std::string, const std::vector<float>*>> named;
    if (!channels.is_none()) {
        auto d = channels.cast<py::dict>();
        extra.reserve(d.size());
        for (auto [k, v] : d) {
            FloatImage c = asImage(v, "write_exr channel");
            if (c.shape(0) != a.shape(0) || c.shape(1) != a.shape(1)) throw py::value_error("write_exr: channel " + py::str(k).cast<std::string>() + " differs in size from the image");
            extra.emplace_back(c.data(), c.data() + c.size());
            named.emplace_back(py::str(k).cast<std::string>(), &extra.back());
        }
    }
    py::gil_scoped_release nogil;
    tb::writeExr(path.string(), img, named);
}

}  // namespace

PYBIND11_MODULE(testbed, m) {
    m.doc() = "The light-transport testbed from Python: load scenes, render with the registered integrators into numpy "
              "arrays (the CLI's bits and sidecar), run experiment configs, read and write the testbed's EXRs.";

    // Bad input is a ValueError carrying the C++ message (the parser's "file:line: ...", the CLI's range texts).
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const std::filesystem::filesystem_error& e) {
            PyErr_SetString(PyExc_OSError, e.what());
        } catch (const std::invalid_argument& e) {
            PyErr_SetString(PyExc_ValueError, e.what());
        } catch (const std::runtime_error& e) {
            PyErr_SetString(PyExc_ValueError, e.what());
        }
    });

    py::class_<PyScene>(m, "Scene", "A scene file read and built once (Embree), with the parser's analysis.")
        .def_property_readonly("path", [](const PyScene& s) { return s.s->path; }, "the file, as resolved")
        .def_property_readonly("luminaires", [](const PyScene& s) { return s.s->scene->features().luminaires; })
        .def_property_readonly("mirrors", [](const PyScene& s) { return s.s->scene->features().mirrors; })
        .def_property_readonly("dielectrics", [](const PyScene& s) { return s.s->scene->features().dielectrics; })
        .def_property_readonly("spheres", [](const PyScene& s) { return s.s->scene->features().spheres; })
        .def_property_readonly("media", [](const PyScene& s) { return s.s->scene->features().media; })
        .def_property_readonly("features", [](const PyScene& s) { return s.s->scene->features().describe(); },
                               "the analysis as the sidecar's scene_features gives it")
        .def_property_readonly("counts", [](const PyScene& s) {
            return py::dict("quads"_a = s.s->desc.quads.size(), "spheres"_a = s.s->desc.spheres.size(),
                            "luminaires"_a = s.s->desc.luminaireCount(), "media"_a = s.s->desc.media.size());
        }, "primitives by kind, as the sidecar's scene_counts")
        .def_property_readonly("bounds", [](const PyScene& s) {
            return py::make_tuple(vec3(s.s->scene->boundsMin()), vec3(s.s->scene->boundsMax()));
        }, "((xmin, ymin, zmin), (xmax, ymax, zmax))")
        .def("__repr__", [](const PyScene& s) { return "<testbed.Scene " + s.s->path + ": " + s.s->scene->features().describe() + ">"; });

    m.def("load_scene", [](const py::object& path) {
        const auto p = py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
        py::gil_scoped_release nogil;
        return PyScene{tb::loadScene(p)};
    }, "path_or_name"_a, "Reads a .geom file (a path, or a name in the project's scenes/, with or without .geom) and builds it. "
       "ValueError with the parser's 'file:line: why' on a bad file.");

    py::class_<PyResult>(m, "RenderResult", "One render: image, extra layers, the sidecar's statistics, the error vs a reference.")
        .def_readonly("image", &PyResult::image, "float32 array, height x width: linear radiance")
        .def_readonly("layers", &PyResult::layers, "the integrator's extra layers, name -> array (e.g. bdpt strategies=true)")
        .def_readonly("stats", &PyResult::stats, "the JSON sidecar the CLI writes, as a dict")
        .def_readonly("error", &PyResult::error, "vs the reference: rmse, rmse_over_mean, mae, rmse_indirect, indirect_pixels; None without one")
        .def_property_readonly("spp", [](const PyResult& r) { return py::object(r.stats["spp"]); })
        .def_property_readonly("seconds", [](const PyResult& r) { return py::object(r.stats["wall_time_s"]); })
        .def("__repr__", [](const PyResult& r) {
            return "<testbed.RenderResult " + py::str(r.stats["integrator"]).cast<std::string>() + " " +
                   py::str(r.stats["width"]).cast<std::string>() + "x" + py::str(r.stats["height"]).cast<std::string>() + ", " +
                   py::str(r.stats["spp"]).cast<std::string>() + " spp, " + py::str(r.stats["wall_time_s"]).cast<std::string>() + " s>";
        });

    // Defaults are the CLI's (JobSpec's).
    m.def("render", &render, "scene"_a, "integrator"_a = tb::JobSpec{}.integrator, "spp"_a = py::none(), "time"_a = py::none(),
          "width"_a = tb::JobSpec{}.width,
          "height"_a = tb::JobSpec{}.height, "max_bounces"_a = tb::JobSpec{}.maxBounces, "seed"_a = tb::JobSpec{}.seed,
          "sampler"_a = std::string(tb::samplerName(tb::kDefaultSampler)), "threads"_a = 0, "camera"_a = py::none(),
          "params"_a = py::none(), "reference"_a = py::none(), "progress"_a = py::none(), "out"_a = py::none(),
          "Renders as `testbed` does (same inputs, same bits, any thread count). scene: a Scene, or a path or name. "
          "spp: passes (default 16; with time, an upper bound, none if not given). time: seconds, in whole passes. "
          "camera: dict (or object) of lookfrom, lookat, vup, vfov. params: dict of the integrator's keys (testbed.integrators()). "
          "reference: an array or an EXR path; the error lands in .error. progress: callable(passes_done, spp, elapsed_s) "
          "after every pass, or True for a bar on stderr. out: also write FILE.exr, .png, .json as the CLI. "
          "Bad input: ValueError with the CLI's message. Ctrl-C stops at the end of the pass under way and raises "
          "KeyboardInterrupt (its .result holds the passes done).");

    m.def("integrators", &integrators, "The registry (the source of `testbed --list`): name, summary, reference, capabilities, params, parts.");

    m.def("run_experiment", &runExperiment, "config"_a, "quick"_a = false, "shard"_a = py::none(), "out"_a = py::none(),
          "quiet"_a = false,
          "Runs an experiment config as `testbed --experiment` (resumable; shard 'I/N' or (I, N)); returns runs.csv as a "
          "pandas DataFrame when pandas imports, else a list of dicts (None for a shard: merge with merge_results). "
          "out: default results/NAME/ (results/NAME_quick/), relative to the working directory.");
    m.def("merge_results", &mergeResults, "dirs"_a, "out"_a, "quiet"_a = false,
          "Merges shard folders into out and finishes it, as `testbed --merge-results`; returns runs.csv as run_experiment.");

    m.def("read_exr", &readExr, "path"_a, "channel"_a = "Y",
          "The testbed's EXR: (float32 array height x width of one channel, header attributes as a dict of strings).");
    m.def("write_exr", &writeExr, "path"_a, "array"_a, "metadata"_a = py::none(), "channels"_a = py::none(),
          "Writes a 2-D array as the testbed's one-channel EXR ('Y'); metadata: header attributes (non-strings as JSON); "
          "channels: further float channels by name (e.g. 'variance.Y').");
}

// One render job: scene + integrator + settings -> image files and a JSON
// sidecar. Shared by the `testbed` CLI, the experiment scripts and the tests.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/scene/camera.h"
#include "core/input/input_file.h"
#include "core/input/scene_desc.h"
#include "core/render/render.h"
#include "core/scene/scene.h"
#include "experiments/pixel_classes.h"

namespace tb {

// A scene read and built once, to be rendered many times (the Python module).
struct LoadedScene {
    std::string path;  // as resolved (resolveScenePath)
    SceneDesc desc;
    std::unique_ptr<const Scene> scene;
};
// Throws ParseError ("file:line: why"); warns on stderr when there is no luminaire.
std::shared_ptr<const LoadedScene> loadScene(const std::string& nameOrPath, uint64_t maxInputBytes = kDefaultMaxInputBytes);

struct JobSpec {
    std::string scene;                // path or name in scenes/
    std::string integrator = "bdpt";
    std::vector<std::string> params;  // key=value
    int width = 640, height = 480;
    int maxBounces = 5;
    uint64_t seed = 1;
    CameraParams camera;
    ForcedEffects forced;
    RenderSettings render;
    std::string out;                  // .exr path; empty = render only
    float gamma = 1, white = 1;       // PNG preview mapping
    std::string commandLine;
    std::string reference;            // EXR to compare against (RMSE in the sidecar)
    std::span<const float> referencePixels;  // instead: width x height in memory (outlives the job)
    std::shared_ptr<const LoadedScene> loaded;  // if set, rendered instead of reading `scene`
    uint64_t maxInputBytes = kDefaultMaxInputBytes;  // bound on each input file
    uint64_t maxMemoryBytes = 0;      // refuse a run estimated above this; 0 = MemAvailable
    PassCallback onPass;              // after every pass (experiments snapshot budgets here)
};

// Error of an image against a reference of the same size.
struct ImageError {
    // rmseOverMean = rmse / mean(reference): a scale-free RMSE, not the harness's relMSE
    // (mean of (x - ref)^2 / (ref^2 + 0.01)).
    double rmse = 0, rmseOverMean = 0, mae = 0;
    double rmseIndirect = 0;  // over pixels that do not see a luminaire directly
    int indirectPixels = 0;
};
// mask (optional): pixels counted in rmseIndirect.
ImageError compareImages(const std::vector<float>& img, const std::vector<float>& ref,
                         const std::vector<char>* mask = nullptr);

struct JobResult {
    RenderStats stats;
    std::vector<float> image;
    std::vector<std::vector<float>> extraLayers;
    std::vector<std::string> extraLayerNames;
    double meanRadiance = 0;
    std::string sceneFeatures, effects, sidecarJson;
    bool hasError = false;
    ImageError error;
    IntegratorStats integratorStats;  // the integrator's own facts (also in the sidecar)
    std::vector<std::pair<std::string, std::string>> parts;  // the shared parts the run used (registry.h partsUsed)
};

// Throws std::runtime_error (ParseError, ParamError) with a clear message on
// bad input; writes nothing in that case.
JobResult runJob(const JobSpec& spec);

// The CLI's ranges (experiments/limits.h), for a spec built elsewhere (the
// Python module): throws std::runtime_error with the words of the CLI's
// validators ("--width must be an integer from 1 to 65536, got 0"). runJob
// itself checks less (its callers may go beyond the CLI, e.g. pt past 64
// bounces).
void checkCliRanges(const JobSpec& spec);

std::string gitRevision();
// The machine a run ran on: its host name and CPU model (/proc/cpuinfo's
// "model name"). Time budgets compare only between alike machines.
std::string hostName();
std::string cpuModel();

// What asked a render to stop early: the CLI's signal handlers note the signal
// (async-signal-safe); the sidecars' notes name it ("SIGINT", "SIGTERM").
void noteInterruptSignal(int sig);
std::string interruptCause();

// The pixel classes (pixel_classes.h) of spec's image: its scene, camera and size.
PixelClasses pixelClasses(const JobSpec& spec);
// Pixels of spec's image that see no luminaire directly, nor in a neighbouring
// pixel (class rest): the mask of ImageError::rmseIndirect.
std::vector<char> indirectPixelMask(const JobSpec& spec);

}  // namespace tb

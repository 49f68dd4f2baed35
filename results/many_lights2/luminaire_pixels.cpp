// One-off analysis for results/many_lights2 (issue 11 follow-up): splits an
// image's squared error against a reference into pixel classes by 8 x 8
// probe rays per pixel, as experiments/job.cpp's indirect mask does:
//   not_lum  no probe in the pixel or its 8 neighbours sees a luminaire (the CLI's mask)
//   inside   all 64 probes see a luminaire (the pixel lies wholly on a fixture)
//   edge     some, not all, probes see one (antialiasing of the fixture's edge)
//   beside   no probe sees one, a neighbour's does
// Usage: luminaire_pixels SCENE REF.exr IMG.exr... ; prints one line per class and image.
// Build (from the worktree, after building testbed):
//   c++ -O2 -std=c++20 -I. results/many_lights2/luminaire_pixels.cpp build/libtestbed_core.a \
//       -lembree3 -ltbb -lOpenEXR-3_1 -lImath-3_1 -lIlmThread-3_1 -lIex-3_1 -lpng -lz -o /tmp/luminaire_pixels
#include <cstdio>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image_io.h"
#include "core/parser.h"
#include "core/scene.h"

int main(int argc, char** argv) {
    if (argc < 4) return std::fprintf(stderr, "usage: %s SCENE REF.exr IMG.exr...\n", argv[0]), 2;
    const tb::Scene scene(tb::parseSceneFile(tb::resolveScenePath(argv[1])));
    const tb::Image ref = tb::readExr(argv[2]);
    const int W = ref.width, H = ref.height;
    const tb::Camera camera(tb::CameraParams{}, W, H);
    std::vector<int> hits(size_t(W) * H, 0);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            for (int k = 0; k < 64; ++k) {
                const auto hit = scene.intersect(
                    camera.generateRay(float(x) + (float(k % 8) + 0.5f) / 8, float(y) + (float(k / 8) + 0.5f) / 8));
                if (hit && scene.material(hit->prim).isEmissive()) ++hits[size_t(y) * W + x];
            }
    const char* names[4] = {"not_lum", "inside", "edge", "beside"};
    std::vector<int> cls(size_t(W) * H, 0);
    int count[4] = {0, 0, 0, 0};
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const int h = hits[size_t(y) * W + x];
            bool near = false;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const int xx = x + dx, yy = y + dy;
                    if (xx >= 0 && yy >= 0 && xx < W && yy < H && hits[size_t(yy) * W + xx] > 0) near = true;
                }
            const int c = h == 64 ? 1 : h > 0 ? 2 : near ? 3 : 0;
            cls[size_t(y) * W + x] = c, ++count[c];
        }
    for (int a = 3; a < argc; ++a) {
        const tb::Image img = tb::readExr(argv[a], {.width = W, .height = H});
        double se[4] = {0, 0, 0, 0}, total = 0;
        for (size_t i = 0; i < img.pixels.size(); ++i) {
            const double d = double(img.pixels[i]) - ref.pixels[i];
            se[cls[i]] += d * d, total += d * d;
        }
        for (int c = 0; c < 4; ++c)
            std::printf("%s %s pixels %d mse %.6g share_of_image_se %.4f\n", argv[a], names[c], count[c],
                        count[c] ? se[c] / count[c] : 0.0, total > 0 ? se[c] / total : 0.0);
        std::printf("%s whole pixels %d mse %.6g\n", argv[a], W * H, total / (double(W) * H));
    }
}

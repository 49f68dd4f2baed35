// Writes a small, varied EXR seed corpus for fuzz_exr into DIR: scanline and
// tiled files, FLOAT / HALF / UINT channels, Y or RGB, every common
// compression, a data window off the origin, and string attributes.
//   make_exr_seeds DIR
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImfTiledOutputFile.h>

#include <cstdio>
#include <string>
#include <vector>

namespace {

void write(const std::string& path, Imf::PixelType type, const std::vector<std::string>& channels, Imf::Compression c,
           bool tiled, int x0, int y0, int w, int h) {
    Imath::Box2i dw({x0, y0}, {x0 + w - 1, y0 + h - 1});
    Imf::Header header(dw, dw);
    header.compression() = c;
    header.insert("testbed:integrator", Imf::StringAttribute("pt"));
    for (const auto& ch : channels) header.channels().insert(ch, Imf::Channel(type));
    if (tiled) header.setTileDescription(Imf::TileDescription(4, 4, Imf::ONE_LEVEL));
    const size_t n = size_t(w) * h;
    std::vector<float> f(n);
    std::vector<unsigned> u(n);
    std::vector<half> hf(n);
    for (size_t i = 0; i < n; ++i) f[i] = float(i) * 0.125f, u[i] = unsigned(i), hf[i] = half(f[i]);
    const size_t size = type == Imf::FLOAT ? 4 : type == Imf::UINT ? 4 : 2;
    char* base = type == Imf::FLOAT ? (char*)f.data() : type == Imf::UINT ? (char*)u.data() : (char*)hf.data();
    Imf::FrameBuffer fb;
    for (const auto& ch : channels) fb.insert(ch, Imf::Slice::Make(type, base, dw, size, size * w));
    if (tiled) {
        Imf::TiledOutputFile file(path.c_str(), header);
        file.setFrameBuffer(fb);
        file.writeTiles(0, file.numXTiles() - 1, 0, file.numYTiles() - 1);
    } else {
        Imf::OutputFile file(path.c_str(), header);
        file.setFrameBuffer(fb);
        file.writePixels(h);
    }
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: make_exr_seeds DIR\n");
        return 2;
    }
    const std::string d = std::string(argv[1]) + "/";
    write(d + "y_float_zip.exr", Imf::FLOAT, {"Y"}, Imf::ZIP_COMPRESSION, false, 0, 0, 5, 3);
    write(d + "y_float_none.exr", Imf::FLOAT, {"Y"}, Imf::NO_COMPRESSION, false, 0, 0, 4, 3);
    write(d + "y_half_rle.exr", Imf::HALF, {"Y"}, Imf::RLE_COMPRESSION, false, 0, 0, 6, 2);
    write(d + "rgb_half_piz.exr", Imf::HALF, {"R", "G", "B"}, Imf::PIZ_COMPRESSION, false, 0, 0, 8, 4);
    write(d + "y_uint_zips.exr", Imf::UINT, {"Y"}, Imf::ZIPS_COMPRESSION, false, 0, 0, 3, 3);
    write(d + "y_float_offset.exr", Imf::FLOAT, {"Y"}, Imf::ZIP_COMPRESSION, false, -3, 7, 4, 2);
    write(d + "y_float_tiled.exr", Imf::FLOAT, {"Y"}, Imf::ZIP_COMPRESSION, true, 0, 0, 9, 5);
    write(d + "r_half_pxr24.exr", Imf::HALF, {"R"}, Imf::PXR24_COMPRESSION, false, 0, 0, 4, 4);
    write(d + "y_half_b44.exr", Imf::HALF, {"Y"}, Imf::B44_COMPRESSION, false, 0, 0, 4, 4);
    write(d + "a_only.exr", Imf::FLOAT, {"A"}, Imf::NO_COMPRESSION, false, 0, 0, 2, 2);
    return 0;
}

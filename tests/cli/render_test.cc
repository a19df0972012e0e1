// SPDX-License-Identifier: Apache-2.0
// `meshadapt render`, `convert / coarsen --quality-field` and `coarsen --report-plot` end to end: the files
// exist, PNGs have the size asked for, show the mesh (not blank) and the legend's colours, SVGs are XML, bad
// input is exit 2 with a message.
#include <cairo.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "clients/cli/render/color_map.h"
#include "core/io/mesh_file.h"
#include "core/quality.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/cli/cli_run.h"

namespace meshadapt {
namespace {

using ::testing::HasSubstr;

using ::meshadapt::testing::Cli;
using CliResult = ::meshadapt::testing::CliRun;

// A PNG read back with cairo: its size, and per pixel (r, g, b) in 0..255.
struct Png {
  int width = 0, height = 0;
  std::vector<uint32_t> rgb;  // 0xRRGGBB, row-major
  // Pixels in columns [x0, x1) that are not the white background.
  double Coverage(int x0, int x1) const {
    int64_t n = 0;
    for (int y = 0; y < height; ++y) {
      for (int x = x0; x < x1; ++x) n += rgb[static_cast<size_t>(y) * width + x] != 0xffffff;
    }
    return static_cast<double>(n) / (static_cast<double>(x1 - x0) * height);
  }
  // Whether some pixel in columns [x0, x1) is within 3 of `c` on each channel.
  bool Has(const render::Rgb& c, int x0 = 0, int x1 = -1) const {
    if (x1 < 0) x1 = width;
    const int r = static_cast<int>(std::lround(c.r * 255)), g = static_cast<int>(std::lround(c.g * 255)),
              b = static_cast<int>(std::lround(c.b * 255));
    for (int y = 0; y < height; ++y) {
      for (int x = x0; x < x1; ++x) {
        const uint32_t p = rgb[static_cast<size_t>(y) * width + x];
        if (std::abs(static_cast<int>(p >> 16) - r) <= 3 && std::abs(static_cast<int>((p >> 8) & 255) - g) <= 3 &&
            std::abs(static_cast<int>(p & 255) - b) <= 3) {
          return true;
        }
      }
    }
    return false;
  }
};

Png ReadPng(const std::string& path) {
  Png png;
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    cairo_surface_flush(s);
    png.width = cairo_image_surface_get_width(s);
    png.height = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    for (int y = 0; y < png.height; ++y) {
      const auto* row = reinterpret_cast<const uint32_t*>(data + static_cast<size_t>(y) * stride);
      for (int x = 0; x < png.width; ++x) png.rgb.push_back(row[x] & 0xffffff);  // opaque: not premultiplied
    }
  }
  cairo_surface_destroy(s);
  return png;
}

// Whether every file parses as XML (one Python for all of them).
bool AreXml(const std::vector<std::string>& paths) {
  std::string command =
      "/usr/bin/python3 -c 'import sys, xml.dom.minidom; [xml.dom.minidom.parse(p) for p in sys.argv[1:]]'";
  for (const std::string& p : paths) command += " " + p;
  command += " 2>/dev/null";
  return std::system(command.c_str()) == 0;
}

using RenderTest = ::meshadapt::testing::CliDirTest;

const std::string kPlate = std::string(MESHADAPT_EXAMPLES) + "/plate_with_hole.msh";
const std::string kBracket = std::string(MESHADAPT_EXAMPLES) + "/bracket.msh";
const std::string kHexPlate = std::string(MESHADAPT_TEST_DATA) + "/coarsen/plate_hole_hex.msh";

// Each bundled example and a HEX8 mesh, by quality and by block, to PNG (read back) and SVG (parsed).
TEST_F(RenderTest, BundledExamplesToPngAndSvg) {
  struct Case {
    std::string in, name;
    double min_coverage[2];  // share of non-background pixels (quality, block): the measured less 5 points
  };
  std::vector<std::string> svgs;
  // Measured (quality / block): plate 0.584 / 0.569, bracket 0.271 / 0.257, HEX8 plate 0.363 / 0.348.
  for (const Case& c : {Case{kPlate, "plate", {0.534, 0.519}}, Case{kBracket, "bracket", {0.221, 0.207}},
                        Case{kHexPlate, "hex", {0.313, 0.298}}}) {
    for (const std::string color : {"quality", "block"}) {
      SCOPED_TRACE(c.name + " " + color);
      const std::string png = Path(c.name + "_" + color + ".png"), svg = Path(c.name + "_" + color + ".svg");
      CliResult run = Cli("render " + c.in + " " + png + " --size 640x480 --color " + color);
      ASSERT_EQ(run.code, 0) << run.output;
      const Png image = ReadPng(png);
      EXPECT_EQ(image.width, 640);
      EXPECT_EQ(image.height, 480);
      std::printf("%s %s: %.3f of the pixels drawn\n", c.name.c_str(), color.c_str(), image.Coverage(0, 640));
      EXPECT_GE(image.Coverage(0, 640), c.min_coverage[color == "quality" ? 0 : 1]);
      if (color == "quality") {
        EXPECT_TRUE(image.Has(render::QualityColor(0)));  // the colour bar's ends
        EXPECT_TRUE(image.Has(render::QualityColor(1)));
      } else {
        EXPECT_TRUE(image.Has(render::CategoryColor(0)));  // the first block's swatch
      }
      run = Cli("render " + c.in + " " + svg + " --color " + color);
      ASSERT_EQ(run.code, 0) << run.output;
      svgs.push_back(svg);
    }
  }
  EXPECT_TRUE(AreXml(svgs));
  EXPECT_FALSE(AreXml({Path("plate_quality.png")}));  // the check can fail
}

// convert --quality-field writes scaled_jacobian in every format with cell data; the readers give it back.
TEST_F(RenderTest, ConvertWritesTheQualityField) {
  const io::MeshFile in = io::ReadMeshFile(kPlate).value();
  const std::vector<double> want = core::ScaledJacobians(in.mesh);
  for (const std::string out : {"q.vtu", "q.vtk", "q.msh", "q.exo"}) {
    SCOPED_TRACE(out);
    const CliResult run =
        Cli("convert " + kPlate + " " + Path(out) + " --quality-field" + (out == "q.msh" ? " --ascii" : ""));
    ASSERT_EQ(run.code, 0) << run.output;
    if (out == "q.exo") continue;  // Exodus element variables: tests/io/exodus_test.cc
    const io::MeshFile back = io::ReadMeshFile(Path(out)).value();
    ASSERT_TRUE(back.cell_data.count("scaled_jacobian"));
    EXPECT_EQ(back.cell_data.at("scaled_jacobian"), want);
  }
}

// coarsen --quality-field marks the changed cells; render draws before / after with them; --report-plot
// draws both histograms.
TEST_F(RenderTest, CoarsenedBeforeAfterAndReportPlot) {
  const std::string out = Path("coarse.vtu"), plot = Path("plot.png"), pair = Path("pair.png");
  CliResult run =
      Cli("coarsen " + kPlate + " " + out + " --box 2.6,0.1,3.9,1.9 --levels 2 --quality-field --report-plot " + plot);
  ASSERT_EQ(run.code, 0) << run.output;
  const io::MeshFile coarse = io::ReadMeshFile(out).value();
  ASSERT_TRUE(coarse.cell_data.count("coarsened"));
  ASSERT_TRUE(coarse.cell_data.count("scaled_jacobian"));
  EXPECT_EQ(coarse.cell_data.at("scaled_jacobian"), core::ScaledJacobians(coarse.mesh));
  int64_t changed = 0;
  for (double x : coarse.cell_data.at("coarsened")) changed += x == 1;
  std::printf("%lld of %d cells coarsened\n", static_cast<long long>(changed), coarse.mesh.ncells());
  EXPECT_GE(changed, 276);  // measured 291 (the 178 region cells and the transition) less 5%
  EXPECT_LT(changed, coarse.mesh.ncells());

  run = Cli("render " + kPlate + " " + out + " " + pair + " --color coarsened --size 1200x500");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("before: "));
  const Png image = ReadPng(pair);
  ASSERT_EQ(image.width, 1200);
  // The before mesh has no coarsened cell, the after mesh has; the legend (bottom, centred) has both.
  const int legend_top = 500 - 56;
  auto has_above_legend = [&](const render::Rgb& c, int x0, int x1) {
    Png top = image;
    top.height = legend_top;
    return top.Has(c, x0, x1);
  };
  EXPECT_FALSE(has_above_legend(render::kCoarsenedColor, 0, 600));
  EXPECT_TRUE(has_above_legend(render::kCoarsenedColor, 600, 1200));
  EXPECT_TRUE(has_above_legend(render::kUnchangedColor, 0, 600));
  EXPECT_TRUE(image.Has(render::kCoarsenedColor));

  const Png histogram = ReadPng(plot);
  EXPECT_EQ(histogram.width, 900);
  EXPECT_EQ(histogram.height, 560);
  EXPECT_TRUE(histogram.Has(render::CategoryColor(0)));  // before
  EXPECT_TRUE(histogram.Has(render::CategoryColor(1)));  // after
}

// Same mesh and options, same bytes, in every picture format (the PDF's creation date is fixed).
TEST_F(RenderTest, PicturesAreDeterministic) {
  for (const std::string ext : {".png", ".svg", ".pdf"}) {
    SCOPED_TRACE(ext);
    const std::string a = Path("a" + ext), b = Path("b" + ext);
    ASSERT_EQ(Cli("render " + kBracket + " " + a + " --size 300x240").code, 0);
    ASSERT_EQ(Cli("render " + kBracket + " " + b + " --size 300x240").code, 0);
    std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
    const std::string bytes_a((std::istreambuf_iterator<char>(fa)), std::istreambuf_iterator<char>());
    const std::string bytes_b((std::istreambuf_iterator<char>(fb)), std::istreambuf_iterator<char>());
    EXPECT_GT(bytes_a.size(), 1000u);
    EXPECT_TRUE(bytes_a == bytes_b);
  }
}

TEST_F(RenderTest, BadInputExitsTwo) {
  const std::string png = Path("x.png");
  CliResult run = Cli("render " + Path("missing.msh") + " " + png);
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.output, HasSubstr("missing.msh: no such file"));
  run = Cli("render " + kPlate + " " + png + " --view diagonal");
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.output, HasSubstr("unknown view 'diagonal' (expected iso, x, y or z)"));
  for (const std::string size : {"640", "0x480", "640x", "axb", "100000x10", "159x480"}) {
    run = Cli("render " + kPlate + " " + png + " --size " + size);
    EXPECT_EQ(run.code, 2) << size;
    EXPECT_THAT(run.output, HasSubstr("--size: '" + size + "' is not WIDTHxHEIGHT"));
  }
  run = Cli("render " + kPlate + " " + Path("x.gif"));
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.output, HasSubstr("unknown picture extension '.gif'; expected .png, .svg or .pdf"));
  run = Cli("render " + kPlate + " " + png + " --color temperature");
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.output, HasSubstr("unknown field 'temperature'"));
  EXPECT_EQ(Cli("render " + png).code, 2);  // no input
  EXPECT_EQ(Cli("render a.msh b.msh c.msh d.png").code, 2);
  run = Cli("coarsen " + kPlate + " " + Path("o.vtu") + " --box 0,0,1,1 --report-plot " + Path("p.bmp"));
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.output, HasSubstr("--report-plot"));
  EXPECT_FALSE(std::filesystem::exists(png));
  // A file without the coarsened array cannot be coloured by it.
  run = Cli("render " + kPlate + " " + png + " --color coarsened");
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.output, HasSubstr("no input has the cell array 'coarsened'"));
}

}  // namespace
}  // namespace meshadapt

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "demoseg/io/plot.hpp"
#include "demoseg/io/png.hpp"
#include "test_support.hpp"

using namespace demoseg;
using io::Rgb;

namespace Catch {
template <>
struct StringMaker<Rgb> {
  static std::string convert(Rgb c) {
    return "(" + std::to_string(c.r) + ", " + std::to_string(c.g) + ", " + std::to_string(c.b) + ")";
  }
};
}  // namespace Catch

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const Rgb kRed{200, 30, 40};
const Rgb kBlue{20, 60, 210};

struct Box {
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;  // inclusive; x1 < x0 when empty
  long count = 0;
};

Box inkBox(const RgbImage& img, Rgb c) {
  Box b;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u)
      if (io::getPixel(img, u, v) == c) {
        b.x0 = std::min(b.x0, u);
        b.y0 = std::min(b.y0, v);
        b.x1 = std::max(b.x1, u);
        b.y1 = std::max(b.y1, v);
        ++b.count;
      }
  return b;
}

long countIn(const RgbImage& img, Rgb c, io::Rect r) {
  long n = 0;
  for (int v = r.y; v < r.y + r.h; ++v)
    for (int u = r.x; u < r.x + r.w; ++u)
      if (io::getPixel(img, u, v) == c) ++n;
  return n;
}

bool near(const RgbImage& img, int u, int v, Rgb c, int radius) {
  for (int dv = -radius; dv <= radius; ++dv)
    for (int du = -radius; du <= radius; ++du) {
      const int x = u + du, y = v + dv;
      if (x >= 0 && y >= 0 && x < img.width && y < img.height && io::getPixel(img, x, y) == c) return true;
    }
  return false;
}

int px(double v) { return static_cast<int>(std::lround(v)); }

io::PlotSpec fixedSpec(double xmin, double xmax, double ymin, double ymax) {
  io::PlotSpec spec;
  spec.title = "test";
  spec.xlabel = "frame";
  spec.ylabel = "value";
  spec.xmin = xmin;
  spec.xmax = xmax;
  spec.ymin = ymin;
  spec.ymax = ymax;
  spec.legend = false;
  return spec;
}

double luminance(Rgb c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; }

}  // namespace

TEST_CASE("text fills exactly its textWidth x textHeight box", "[plot][text]") {
  REQUIRE(io::textWidth("", 3) == 0);
  REQUIRE(io::textWidth("a", 1) == 5);
  REQUIRE(io::textWidth("ab", 3) == 33);
  REQUIRE(io::textHeight(2) == 14);

  // 'H' touches all four sides of its 5x7 cell, so an "H...H" string's ink box is the whole text box.
  const std::string text = "Hello, plot 0.25 -> [ok] H";
  for (int scale : {1, 2, 3}) {
    RgbImage img(500, 60, 3, 0);
    io::drawText(img, 7, 9, text, Rgb{255, 255, 255}, scale);
    const Box b = inkBox(img, Rgb{255, 255, 255});
    CHECK(b.x0 == 7);
    CHECK(b.y0 == 9);
    CHECK(b.x1 == 7 + io::textWidth(text, scale) - 1);
    CHECK(b.y1 == 9 + io::textHeight(scale) - 1);
  }

  RgbImage v(60, 400, 3, 0);
  io::drawTextVertical(v, 11, 5, text, Rgb{255, 255, 255}, 2);
  const Box vb = inkBox(v, Rgb{255, 255, 255});
  CHECK(vb.x0 == 11);
  CHECK(vb.x1 == 11 + io::textHeight(2) - 1);
  CHECK(vb.y0 == 5);
  CHECK(vb.y1 == 5 + io::textWidth(text, 2) - 1);
}

TEST_CASE("every printable glyph has ink inside its own cell", "[plot][text]") {
  for (int ch = 33; ch <= 126; ++ch) {
    RgbImage img(20, 20, 3, 0);
    io::drawText(img, 3, 4, std::string(1, static_cast<char>(ch)), Rgb{1, 2, 3});
    const Box b = inkBox(img, Rgb{1, 2, 3});
    INFO("glyph '" << static_cast<char>(ch) << "'");
    REQUIRE(b.count > 0);
    CHECK(b.x0 >= 3);
    CHECK(b.x1 < 3 + 5);
    CHECK(b.y0 >= 4);
    CHECK(b.y1 < 4 + 7);
  }
  RgbImage img(20, 20, 3, 0);
  io::drawText(img, 0, 0, " ", Rgb{1, 2, 3});
  CHECK(inkBox(img, Rgb{1, 2, 3}).count == 0);
  // Text running off the image is clipped, not an out-of-bounds write.
  io::drawText(img, -3, 15, "WWWWWW", Rgb{1, 2, 3}, 2);
  CHECK(inkBox(img, Rgb{1, 2, 3}).count > 0);
  // A byte outside ASCII 32..126 is drawn as '?'.
  RgbImage q1(10, 10, 3, 0), q2(10, 10, 3, 0);
  io::drawText(q1, 1, 1, "\x01", Rgb{9, 9, 9});
  io::drawText(q2, 1, 1, "?", Rgb{9, 9, 9});
  CHECK(q1.data == q2.data);
}

TEST_CASE("ticks are 1/2/5 x 10^k multiples covering the range", "[plot][ticks]") {
  const std::vector<std::pair<double, double>> ranges = {{0, 1},          {0, 97},       {-3.7, 12.2},
                                                         {0.0013, 0.0071}, {1e5, 3.4e6}, {-50, -2},
                                                         {0, 1750},       {-0.4, 0.4},   {7, 7.0001}};
  for (const auto& [lo, hi] : ranges) {
    INFO("range [" << lo << ", " << hi << "]");
    const std::vector<double> t = io::niceTicks(lo, hi, 6);
    REQUIRE(t.size() >= 2);
    CHECK(t.size() <= 13);
    // From niceStep, not t[1] - t[0]: the difference cancels badly for narrow ranges far from 0.
    const double step = io::niceStep(lo, hi, 6);
    CHECK(t[1] - t[0] == Approx(step).epsilon(1e-6));
    const double mant = step / std::pow(10.0, std::floor(std::log10(step) + 1e-9));
    CHECK((std::abs(mant - 1) < 1e-6 || std::abs(mant - 2) < 1e-6 || std::abs(mant - 5) < 1e-6));
    for (std::size_t i = 0; i < t.size(); ++i) {
      CHECK(std::abs(t[i] / step - std::round(t[i] / step)) < 1e-6);
      if (i > 0) CHECK(std::abs((t[i] - t[i - 1]) - step) < step * 1e-6 + std::abs(t[i]) * 1e-12);
    }
    // Covering: no room for another tick inside the range at either end.
    CHECK(t.front() >= lo - step * 1e-6);
    CHECK(t.front() - step < lo);
    CHECK(t.back() <= hi + step * 1e-6);
    CHECK(t.back() + step > hi);
  }
  CHECK(io::niceStep(0, 10, 5) == Approx(2.0));
  CHECK(io::niceStep(0, 1, 10) == Approx(0.1));
  CHECK(io::niceStep(0, 350, 6) == Approx(50.0));

  CHECK(io::formatTick(0.5, 0.1) == "0.5");
  CHECK(io::formatTick(0.25, 0.05) == "0.25");
  CHECK(io::formatTick(1000, 500) == "1000");
  CHECK(io::formatTick(-1e-17, 0.2) == "0.0");
  CHECK(io::formatTick(-0.0, 1) == "0");
  CHECK(io::formatTick(-2.5, 0.5) == "-2.5");
}

TEST_CASE("blending and primitives set the expected pixels", "[plot][primitives]") {
  CHECK(io::blend(Rgb{0, 0, 0}, Rgb{255, 255, 255}, 0.5) == Rgb{128, 128, 128});
  CHECK(io::blend(Rgb{10, 20, 30}, Rgb{200, 100, 0}, 2.0) == Rgb{200, 100, 0});
  CHECK(io::blend(Rgb{10, 20, 30}, Rgb{200, 100, 0}, -1.0) == Rgb{10, 20, 30});

  for (int thick : {1, 2, 3}) {
    RgbImage img(30, 12, 3, 0);
    io::drawLine(img, 2, 5, 12, 5, kRed, thick);
    const Box b = inkBox(img, kRed);
    INFO("thickness " << thick);
    CHECK(b.y1 - b.y0 + 1 == thick);
    CHECK(b.y0 <= 5);
    CHECK(b.y1 >= 5);
    CHECK(b.count == (11L + thick - 1) * thick);  // 2x2 and 3x3 brushes overhang the ends by thick - 1
  }

  RgbImage diag(20, 20, 3, 0);
  io::drawLine(diag, 1, 1, 15, 15, kRed);
  for (int i = 1; i <= 15; ++i) CHECK(io::getPixel(diag, i, i) == kRed);
  CHECK(inkBox(diag, kRed).count == 15);

  RgbImage clipped(40, 40, 3, 0);
  io::drawLine(clipped, -1e12, 3, 1e12, 3, kRed, 1, io::Rect{0, 0, 5, 5});
  const Box cb = inkBox(clipped, kRed);
  CHECK(cb.count == 5);
  CHECK(cb.x1 == 4);

  RgbImage disc(20, 20, 3, 0);
  io::drawCircle(disc, 10, 10, 3, kBlue, true);
  CHECK(inkBox(disc, kBlue).count == 29);  // integer points with x^2 + y^2 <= 9
  RgbImage ring(30, 30, 3, 0);
  io::drawCircle(ring, 15, 15, 8, kBlue, false);
  for (int v = 0; v < 30; ++v)
    for (int u = 0; u < 30; ++u)
      if (io::getPixel(ring, u, v) == kBlue) {
        const double d = std::hypot(u - 15.0, v - 15.0);
        CHECK(d >= 7.5);
        CHECK(d < 8.5);
      }

  RgbImage r(10, 10, 3, 0);
  io::fillRect(r, 8, 8, 5, 5, kRed);  // partly outside
  CHECK(inkBox(r, kRed).count == 4);
  io::drawRect(r, 0, 0, 4, 3, kBlue);
  CHECK(inkBox(r, kBlue).count == 10);

  LabelImage gray(4, 4);
  REQUIRE_THROWS_AS(io::drawText(gray, 0, 0, "x", kRed), std::invalid_argument);
}

TEST_CASE("series pixels land where the documented axis mapping puts them", "[plot][mapping]") {
  const io::PlotSpec spec = fixedSpec(0, 10, 0, 10);
  for (double width : {1.0, 3.0}) {
    io::Series s{"s", {0, 2, 4, 6, 8, 10}, {1, 3, 2, 8, 5, 9}, kRed};
    s.width_px = width;
    const io::PlotLayout L = io::computePlotLayout(spec, {s});
    const RgbImage img = io::renderLinePlot(spec, {s});
    REQUIRE(img.width == spec.width);
    REQUIRE(img.height == spec.height);

    // The mapping itself: limits on the frame, linear in between.
    CHECK(L.toPixelX(0) == Approx(L.left));
    CHECK(L.toPixelX(10) == Approx(L.right));
    CHECK(L.toPixelY(0) == Approx(L.bottom));
    CHECK(L.toPixelY(10) == Approx(L.top));
    CHECK(L.toPixelX(5) == Approx((L.left + L.right) / 2.0));
    CHECK(L.left > 0);
    CHECK(L.right < spec.width - 1);
    CHECK(L.top > 0);
    CHECK(L.bottom < spec.height - 1);

    INFO("width " << width);
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      const int u = px(L.toPixelX(s.x[i])), v = px(L.toPixelY(s.y[i]));
      INFO("point " << i << " at pixel (" << u << ", " << v << ")");
      CHECK(io::getPixel(img, u, v) == kRed);
    }
    // Midpoints of segments, within Bresenham's rounding.
    for (std::size_t i = 0; i + 1 < s.x.size(); ++i) {
      const double mx = 0.5 * (s.x[i] + s.x[i + 1]), my = 0.5 * (s.y[i] + s.y[i + 1]);
      CHECK(near(img, px(L.toPixelX(mx)), px(L.toPixelY(my)), kRed, 1));
    }
    // A point off the line and off the grid (ticks at whole numbers here) stays paper-white.
    CHECK(io::getPixel(img, px(L.toPixelX(3.5)), px(L.toPixelY(7.3))) == Rgb{255, 255, 255});
    // Nothing of the series outside the plot area.
    const Box b = inkBox(img, kRed);
    CHECK(b.count == countIn(img, kRed, L.area()));
  }
}

TEST_CASE("NaN values break the line and leave the gap empty", "[plot][nan]") {
  const io::PlotSpec spec = fixedSpec(0, 4, 0, 6);
  io::Series s{"gap", {0, 1, 2, 3, 4}, {1, 2, kNaN, 4, 5}, kRed};
  s.width_px = 2;
  const io::PlotLayout L = io::computePlotLayout(spec, {s});
  const RgbImage img = io::renderLinePlot(spec, {s});
  const int u1 = px(L.toPixelX(1)), u3 = px(L.toPixelX(3));
  CHECK(io::getPixel(img, u1, px(L.toPixelY(2))) == kRed);
  CHECK(io::getPixel(img, u3, px(L.toPixelY(4))) == kRed);
  const io::Rect between{u1 + 2, 0, (u3 - 2) - (u1 + 2), img.height};
  REQUIRE(between.w > 50);
  CHECK(countIn(img, kRed, between) == 0);
  // ... while the segments on either side are drawn.
  CHECK(countIn(img, kRed, io::Rect{px(L.toPixelX(0)), 0, u1 - px(L.toPixelX(0)), img.height}) > 0);

  // An isolated sample between two gaps is still visible.
  io::Series dot{"dot", {0, 1, 2}, {kNaN, 3, kNaN}, kBlue};
  const RgbImage img2 = io::renderLinePlot(spec, {dot});
  CHECK(io::getPixel(img2, u1, px(L.toPixelY(3))) == kBlue);
  CHECK(inkBox(img2, kBlue).count <= 9);
  // A NaN x breaks the line just the same.
  io::Series xnan{"xnan", {0, 1, kNaN, 3, 4}, {1, 2, 3, 4, 5}, kRed};
  CHECK(countIn(io::renderLinePlot(spec, {xnan}), kRed, between) == 0);
}

TEST_CASE("out-of-range values are clipped at the plot frame", "[plot][clip]") {
  const io::PlotSpec spec = fixedSpec(0, 4, 0, 1);
  io::Series s{"spiky", {0, 1, 2, 3, 4}, {0.5, 5, 0.5, -3, 0.5}, kRed};
  s.width_px = 3;
  const io::PlotLayout L = io::computePlotLayout(spec, {s});
  const RgbImage img = io::renderLinePlot(spec, {s});
  const Box b = inkBox(img, kRed);
  REQUIRE(b.count > 0);
  CHECK(b.count == countIn(img, kRed, L.area()));
  CHECK(b.y0 == L.top);
  CHECK(b.y1 == L.bottom);
  // The upward segment leaves through the top where y = 1: x = 0.5 / 4.5.
  CHECK(near(img, px(L.toPixelX(0.5 / 4.5)), L.top, kRed, 1));
  // Nothing is drawn where the data is beyond the range (around the spike at x = 1).
  CHECK(io::getPixel(img, px(L.toPixelX(1)), L.top + 5) != kRed);
  // And the in-range samples are where they belong.
  CHECK(io::getPixel(img, px(L.toPixelX(2)), px(L.toPixelY(0.5))) == kRed);

  // Explicit x limits clip in x too; segments entirely outside do not appear at all.
  io::PlotSpec narrow = fixedSpec(1.5, 2.5, 0, 1);
  const io::PlotLayout Ln = io::computePlotLayout(narrow, {s});
  const RgbImage img2 = io::renderLinePlot(narrow, {s});
  const Box b2 = inkBox(img2, kRed);
  CHECK(b2.count == countIn(img2, kRed, Ln.area()));
  CHECK(b2.count > 0);
}

TEST_CASE("automatic ranges cover the data and start and end on ticks", "[plot][range]") {
  io::PlotSpec spec;
  io::Series s{"a", {0, 1, 2, 3, 57}, {-0.013, 0.4, 0.21, kNaN, 0.37}, kRed};
  const io::PlotLayout L = io::computePlotLayout(spec, {s});
  CHECK(L.xmin <= 0);
  CHECK(L.xmax >= 57);
  CHECK(L.ymin <= -0.013);
  CHECK(L.ymax >= 0.4);
  REQUIRE(L.xticks.size() >= 2);
  REQUIRE(L.yticks.size() >= 2);
  CHECK(L.xticks.front() == Approx(L.xmin));
  CHECK(L.xticks.back() == Approx(L.xmax));
  CHECK(L.yticks.front() == Approx(L.ymin));
  CHECK(L.yticks.back() == Approx(L.ymax));
  // Widening is at most one tick step on each side.
  const double ystep = L.yticks[1] - L.yticks[0];
  CHECK(L.ymin > -0.013 - ystep);
  CHECK(L.ymax < 0.4 + ystep);

  // One set limit keeps its value, the other end still comes from the data.
  spec.ymin = 0.0;
  const io::PlotLayout L2 = io::computePlotLayout(spec, {s});
  CHECK(L2.ymin == 0.0);
  CHECK(L2.ymax >= 0.4);

  // Degenerate inputs still give a usable axis.
  const io::PlotLayout Lc = io::computePlotLayout(io::PlotSpec{}, {io::Series{"c", {3, 3}, {2, 2}, kRed}});
  CHECK(Lc.xmin < 3);
  CHECK(Lc.xmax > 3);
  CHECK(Lc.ymin < 2);
  CHECK(Lc.ymax > 2);
  const io::PlotLayout Le = io::computePlotLayout(io::PlotSpec{}, {});
  CHECK(Le.xmin < Le.xmax);

  io::PlotSpec bad;
  bad.ymin = 1.0;
  bad.ymax = 1.0;
  CHECK_THROWS_AS(io::computePlotLayout(bad, {}), std::invalid_argument);
  CHECK_THROWS_AS(io::renderLinePlot(io::PlotSpec{}, {io::Series{"m", {1, 2}, {1}, kRed}}), std::invalid_argument);
  io::PlotSpec tiny;
  tiny.width = 30;
  tiny.height = 30;
  CHECK_THROWS_AS(io::renderLinePlot(tiny, {}), std::invalid_argument);
}

TEST_CASE("dashed series alternate ink and paper along the line", "[plot][dash]") {
  const io::PlotSpec spec = fixedSpec(0, 10, 0, 1);
  io::Series solid{"solid", {0, 10}, {0.3, 0.3}, kRed};
  io::Series dashed{"dashed", {0, 10}, {0.7, 0.7}, kBlue};
  dashed.dashed = true;
  const io::PlotLayout L = io::computePlotLayout(spec, {solid, dashed});
  const RgbImage img = io::renderLinePlot(spec, {solid, dashed});
  auto runs = [&](int row, Rgb c, int& on) {
    int changes = 0;
    bool prev = false;
    on = 0;
    for (int u = L.left + 1; u < L.right; ++u) {
      const bool ink = io::getPixel(img, u, row) == c;
      on += ink;
      if (u > L.left + 1 && ink != prev) ++changes;
      prev = ink;
    }
    return changes;
  };
  int on_solid = 0, on_dashed = 0;
  CHECK(runs(px(L.toPixelY(0.3)), kRed, on_solid) == 0);
  CHECK(on_solid == L.right - L.left - 1);
  CHECK(runs(px(L.toPixelY(0.7)), kBlue, on_dashed) >= 20);
  CHECK(on_dashed > (L.right - L.left) / 3);
  CHECK(on_dashed < L.right - L.left - 1);
}

TEST_CASE("the legend names the series and avoids the data", "[plot][legend]") {
  io::PlotSpec spec = fixedSpec(0, 10, 0, 10);
  // Data only in the upper right, so the preferred top-right legend corner would hide it.
  io::Series a{"displacement", {6, 7, 8, 9, 10}, {9, 8, 9.5, 8.5, 9}, kRed};
  io::Series b{"index", {6, 10}, {6, 7}, kBlue};
  b.dashed = true;
  io::Series unnamed{"", {6, 10}, {7.5, 7.5}, Rgb{0, 150, 0}};
  const io::PlotLayout L = io::computePlotLayout(spec, {a, b, unnamed});
  const RgbImage off = io::renderLinePlot(spec, {a, b, unnamed});
  spec.legend = true;
  const RgbImage on = io::renderLinePlot(spec, {a, b, unnamed});
  // Black ink inside the plot area is only legend text (tick labels and titles are outside).
  CHECK(countIn(off, Rgb{0, 0, 0}, L.area()) == 0);
  CHECK(countIn(on, Rgb{0, 0, 0}, L.area()) > 0);
  CHECK(countIn(on, Rgb{0, 0, 0}, L.area()) < 2 * (io::textWidth("displacement") + io::textWidth("index")) * 7);
  // Every data pixel of the legend-free picture survives.
  for (Rgb c : {kRed, kBlue, Rgb{0, 150, 0}})
    for (int v = L.top; v <= L.bottom; ++v)
      for (int u = L.left; u <= L.right; ++u)
        if (io::getPixel(off, u, v) == c) REQUIRE(io::getPixel(on, u, v) == c);
  // The legend's line samples add pixels in the two named series' colours only.
  CHECK(inkBox(on, kRed).count > inkBox(off, kRed).count);
  CHECK(inkBox(on, kBlue).count > inkBox(off, kBlue).count);
  CHECK(inkBox(on, Rgb{0, 150, 0}).count == inkBox(off, Rgb{0, 150, 0}).count);
}

TEST_CASE("a written plot reads back with the same size and pixels", "[plot][png]") {
  test::TempDir dir("plot");
  io::PlotSpec spec;
  spec.width = 640;
  spec.height = 360;
  spec.title = "round trip";
  const std::vector<io::Series> series = {{"a", {0, 1, 2, 3}, {0, 1, 4, 9}, io::seriesColour(0)}};
  io::writeLinePlot(dir / "p.png", spec, series);
  const RgbImage back = io::readPngRgb(dir / "p.png");
  CHECK(back.width == 640);
  CHECK(back.height == 360);
  CHECK(back.data == io::renderLinePlot(spec, series).data);
}

TEST_CASE("example: a Fig. 9 style figure and an annotated panel picture", "[plot][example]") {
  test::TempDir dir("plotfig");
  // Per-frame plane displacement for three aligners, with a tracking loss (NaN) and a blow-up beyond the
  // axis that the figure truncates, plus the segmentation index on a second plot.
  const int frames = 120;
  std::vector<double> f, icp, odo, narf, seg_a, seg_b;
  for (int i = 0; i < frames; ++i) {
    f.push_back(i);
    icp.push_back(0.004 + 0.002 * std::sin(i * 0.21));
    odo.push_back(0.01 + 0.0004 * i);
    narf.push_back(i >= 40 && i < 48 ? kNaN : (i > 90 ? 0.02 + 0.01 * (i - 90) : 0.012 + 0.006 * std::cos(i * 0.4)));
    seg_a.push_back(0.9 - 0.1 * std::exp(-i / 10.0));
    seg_b.push_back(0.75 + 0.05 * std::sin(i * 0.1));
  }
  io::PlotSpec disp;
  disp.title = "Plane displacement per frame";
  disp.xlabel = "frame";
  disp.ylabel = "displacement [m]";
  disp.ymin = 0.0;
  disp.ymax = 0.06;
  std::vector<io::Series> ds = {{"ICP + odometry prior", f, icp, io::seriesColour(0)},
                                {"odometry only", f, odo, io::seriesColour(1)},
                                {"SAC-IA NARF", f, narf, io::seriesColour(2)}};
  ds[1].dashed = true;
  ds[2].marker_px = 4;
  io::PlotSpec seg;
  seg.title = "Segmentation index";
  seg.xlabel = "frame";
  seg.ylabel = "index";
  seg.ymin = 0.0;
  seg.ymax = 1.0;
  const std::vector<io::Series> ss = {{"walls", f, seg_a, io::seriesColour(0)},
                                      {"obstacles", f, seg_b, io::seriesColour(3), true}};
  const RgbImage a = io::renderLinePlot(disp, ds);
  const RgbImage b = io::renderLinePlot(seg, ss);
  io::writePngRgb(dir / "fig9a.png", a);
  io::writePngRgb(dir / "fig9b.png", b);

  // An annotated "front view": a depth ramp with a missing block, a label image and a caption overlay.
  DepthImage depth(160, 120);
  LabelImage labels(160, 120);
  for (int v = 0; v < 120; ++v)
    for (int u = 0; u < 160; ++u) {
      const bool hole = u > 100 && u < 130 && v > 20 && v < 50;
      depth.at(u, v) = hole ? 0 : static_cast<std::uint16_t>(1000 + 20 * u);
      labels.at(u, v) = hole ? kNoReading : (u > 40 && u < 80 && v > 60 ? kObstacle : kWall);
    }
  RgbImage front = io::depthToRgb(depth, 1000.0, 1.0, 4.2);
  io::drawLabel(front, 4, 4, "frame 17", Rgb{255, 255, 255}, Rgb{0, 0, 0});
  const RgbImage panels = io::renderPanels({front, io::labelsToRgb(labels), a}, 2, {"depth", "labels", "Fig. 9a"});
  io::writePngRgb(dir / "panels.png", panels);

  CHECK(io::readPngRgb(dir / "fig9a.png").width == 800);
  CHECK(io::readPngRgb(dir / "fig9b.png").height == 450);
  const RgbImage p = io::readPngRgb(dir / "panels.png");
  // Column widths 800 (plot) and 160 (labels), row heights image + caption gap + caption, 8 px apart.
  CHECK(p.width == 8 + 800 + 8 + 160 + 8);
  CHECK(p.height == 8 + (120 + 4 + 7) + 8 + (450 + 4 + 7) + 8);
  // Set DEMOSEG_PLOT_OUT=<folder> to keep the pictures for a look.
  if (const char* out = std::getenv("DEMOSEG_PLOT_OUT")) {
    std::filesystem::create_directories(out);
    io::writePngRgb(std::string(out) + "/fig9a.png", a);
    io::writePngRgb(std::string(out) + "/fig9b.png", b);
    io::writePngRgb(std::string(out) + "/panels.png", panels);
  }
}

TEST_CASE("panels place every image once, with captions below", "[plot][panels]") {
  const RgbImage red(40, 30, 3, 0);
  RgbImage r = red;
  io::fillRect(r, 0, 0, 40, 30, kRed);
  RgbImage b(20, 50, 3, 0);
  io::fillRect(b, 0, 0, 20, 50, kBlue);
  const Image<std::uint8_t> gray(10, 10, 1, 77);
  const RgbImage p = io::renderPanels({r, b, gray}, 2, {"red", "blue"});
  CHECK(inkBox(p, kRed).count == 40 * 30);
  CHECK(inkBox(p, kBlue).count == 20 * 50);
  CHECK(inkBox(p, Rgb{77, 77, 77}).count == 100);
  const Box rb = inkBox(p, kRed), bb = inkBox(p, kBlue), gb = inkBox(p, Rgb{77, 77, 77});
  CHECK(rb.x1 < bb.x0);  // side by side in the first row
  CHECK(gb.y0 > std::max(rb.y1, bb.y1));  // third image on the second row
  // Caption ink sits below its image, within the image's cell columns.
  const Box caps = inkBox(p, Rgb{0, 0, 0});
  REQUIRE(caps.count > 0);
  CHECK(caps.y0 > rb.y1);
  CHECK(caps.y1 < gb.y0);
  CHECK_THROWS_AS(io::renderPanels({r}, 0, {}), std::invalid_argument);
  CHECK_THROWS_AS(io::renderPanels({}, 1, {}), std::invalid_argument);
}

TEST_CASE("colour maps and depth pictures", "[plot][colour]") {
  double prev = -1;
  for (int i = 0; i <= 64; ++i) {
    const double l = luminance(io::colourMap(i / 64.0));
    CHECK(l > prev);
    prev = l;
  }
  const Rgb lo = io::colourMap(0), hi = io::colourMap(1);
  CHECK(std::abs(lo.r - 68) <= 8);
  CHECK(std::abs(lo.b - 84) <= 8);
  CHECK(std::abs(hi.r - 253) <= 8);
  CHECK(std::abs(hi.g - 231) <= 8);
  CHECK(io::colourMap(-3) == lo);
  CHECK(io::colourMap(7) == hi);
  CHECK(io::turboMap(0.5) != io::turboMap(0.0));

  DepthImage d(4, 1);
  d.at(0, 0) = 0;     // no reading
  d.at(1, 0) = 500;   // 0.5 m, below zmin
  d.at(2, 0) = 2000;  // 2 m, the middle
  d.at(3, 0) = 9000;  // beyond zmax
  const RgbImage c = io::depthToRgb(d, 1000.0, 1.0, 3.0);
  REQUIRE(c.channels == 3);
  CHECK(io::getPixel(c, 0, 0) == Rgb{0, 0, 0});
  CHECK(io::getPixel(c, 1, 0) == lo);
  CHECK(io::getPixel(c, 2, 0) == io::colourMap(0.5));
  CHECK(io::getPixel(c, 3, 0) == hi);
  CHECK_THROWS_AS(io::depthToRgb(d, 1000.0, 3.0, 1.0), std::invalid_argument);

  LabelImage l(4, 1);
  l.at(0, 0) = kNoReading;
  l.at(1, 0) = kWall;
  l.at(2, 0) = kObstacle;
  l.at(3, 0) = kOther;
  const RgbImage lc = io::labelsToRgb(l);
  CHECK(io::getPixel(lc, 0, 0) == Rgb{0, 0, 0});
  CHECK(io::getPixel(lc, 1, 0) != io::getPixel(lc, 2, 0));
  CHECK(io::getPixel(lc, 2, 0) != io::getPixel(lc, 3, 0));
}

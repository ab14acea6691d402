#include "demoseg/io/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "demoseg/io/png.hpp"

namespace demoseg::io {
namespace {

// Classic 5x7 LCD font, ASCII 32..126. One byte per column, bit 0 = top row, so a glyph is 5 bytes.
constexpr std::uint8_t kFont[95][5] = {
    {0x00, 0x00, 0x00, 0x00, 0x00}, {0x00, 0x00, 0x5F, 0x00, 0x00}, {0x00, 0x07, 0x00, 0x07, 0x00},  //  !"
    {0x14, 0x7F, 0x14, 0x7F, 0x14}, {0x24, 0x2A, 0x7F, 0x2A, 0x12}, {0x23, 0x13, 0x08, 0x64, 0x62},  // #$%
    {0x36, 0x49, 0x55, 0x22, 0x50}, {0x00, 0x05, 0x03, 0x00, 0x00}, {0x00, 0x1C, 0x22, 0x41, 0x00},  // &'(
    {0x00, 0x41, 0x22, 0x1C, 0x00}, {0x14, 0x08, 0x3E, 0x08, 0x14}, {0x08, 0x08, 0x3E, 0x08, 0x08},  // )*+
    {0x00, 0x50, 0x30, 0x00, 0x00}, {0x08, 0x08, 0x08, 0x08, 0x08}, {0x00, 0x60, 0x60, 0x00, 0x00},  // ,-.
    {0x20, 0x10, 0x08, 0x04, 0x02}, {0x3E, 0x51, 0x49, 0x45, 0x3E}, {0x00, 0x42, 0x7F, 0x40, 0x00},  // /01
    {0x42, 0x61, 0x51, 0x49, 0x46}, {0x21, 0x41, 0x45, 0x4B, 0x31}, {0x18, 0x14, 0x12, 0x7F, 0x10},  // 234
    {0x27, 0x45, 0x45, 0x45, 0x39}, {0x3C, 0x4A, 0x49, 0x49, 0x30}, {0x01, 0x71, 0x09, 0x05, 0x03},  // 567
    {0x36, 0x49, 0x49, 0x49, 0x36}, {0x06, 0x49, 0x49, 0x29, 0x1E}, {0x00, 0x36, 0x36, 0x00, 0x00},  // 89:
    {0x00, 0x56, 0x36, 0x00, 0x00}, {0x08, 0x14, 0x22, 0x41, 0x00}, {0x14, 0x14, 0x14, 0x14, 0x14},  // ;<=
    {0x00, 0x41, 0x22, 0x14, 0x08}, {0x02, 0x01, 0x51, 0x09, 0x06}, {0x32, 0x49, 0x79, 0x41, 0x3E},  // >?@
    {0x7E, 0x11, 0x11, 0x11, 0x7E}, {0x7F, 0x49, 0x49, 0x49, 0x36}, {0x3E, 0x41, 0x41, 0x41, 0x22},  // ABC
    {0x7F, 0x41, 0x41, 0x22, 0x1C}, {0x7F, 0x49, 0x49, 0x49, 0x41}, {0x7F, 0x09, 0x09, 0x09, 0x01},  // DEF
    {0x3E, 0x41, 0x49, 0x49, 0x7A}, {0x7F, 0x08, 0x08, 0x08, 0x7F}, {0x00, 0x41, 0x7F, 0x41, 0x00},  // GHI
    {0x20, 0x40, 0x41, 0x3F, 0x01}, {0x7F, 0x08, 0x14, 0x22, 0x41}, {0x7F, 0x40, 0x40, 0x40, 0x40},  // JKL
    {0x7F, 0x02, 0x0C, 0x02, 0x7F}, {0x7F, 0x04, 0x08, 0x10, 0x7F}, {0x3E, 0x41, 0x41, 0x41, 0x3E},  // MNO
    {0x7F, 0x09, 0x09, 0x09, 0x06}, {0x3E, 0x41, 0x51, 0x21, 0x5E}, {0x7F, 0x09, 0x19, 0x29, 0x46},  // PQR
    {0x46, 0x49, 0x49, 0x49, 0x31}, {0x01, 0x01, 0x7F, 0x01, 0x01}, {0x3F, 0x40, 0x40, 0x40, 0x3F},  // STU
    {0x1F, 0x20, 0x40, 0x20, 0x1F}, {0x3F, 0x40, 0x38, 0x40, 0x3F}, {0x63, 0x14, 0x08, 0x14, 0x63},  // VWX
    {0x07, 0x08, 0x70, 0x08, 0x07}, {0x61, 0x51, 0x49, 0x45, 0x43}, {0x00, 0x7F, 0x41, 0x41, 0x00},  // YZ[
    {0x02, 0x04, 0x08, 0x10, 0x20}, {0x00, 0x41, 0x41, 0x7F, 0x00}, {0x04, 0x02, 0x01, 0x02, 0x04},  // \]^
    {0x40, 0x40, 0x40, 0x40, 0x40}, {0x00, 0x01, 0x02, 0x04, 0x00}, {0x20, 0x54, 0x54, 0x54, 0x78},  // _`a
    {0x7F, 0x48, 0x44, 0x44, 0x38}, {0x38, 0x44, 0x44, 0x44, 0x20}, {0x38, 0x44, 0x44, 0x48, 0x7F},  // bcd
    {0x38, 0x54, 0x54, 0x54, 0x18}, {0x08, 0x7E, 0x09, 0x01, 0x02}, {0x0C, 0x52, 0x52, 0x52, 0x3E},  // efg
    {0x7F, 0x08, 0x04, 0x04, 0x78}, {0x00, 0x44, 0x7D, 0x40, 0x00}, {0x20, 0x40, 0x44, 0x3D, 0x00},  // hij
    {0x7F, 0x10, 0x28, 0x44, 0x00}, {0x00, 0x41, 0x7F, 0x40, 0x00}, {0x7C, 0x04, 0x18, 0x04, 0x78},  // klm
    {0x7C, 0x08, 0x04, 0x04, 0x78}, {0x38, 0x44, 0x44, 0x44, 0x38}, {0x7C, 0x14, 0x14, 0x14, 0x08},  // nop
    {0x08, 0x14, 0x14, 0x18, 0x7C}, {0x7C, 0x08, 0x04, 0x04, 0x08}, {0x48, 0x54, 0x54, 0x54, 0x20},  // qrs
    {0x04, 0x3F, 0x44, 0x40, 0x20}, {0x3C, 0x40, 0x40, 0x20, 0x7C}, {0x1C, 0x20, 0x40, 0x20, 0x1C},  // tuv
    {0x3C, 0x40, 0x30, 0x40, 0x3C}, {0x44, 0x28, 0x10, 0x28, 0x44}, {0x0C, 0x50, 0x50, 0x50, 0x3C},  // wxy
    {0x44, 0x64, 0x54, 0x4C, 0x44}, {0x00, 0x08, 0x36, 0x41, 0x00}, {0x00, 0x00, 0x7F, 0x00, 0x00},  // z{|
    {0x00, 0x41, 0x36, 0x08, 0x00}, {0x04, 0x02, 0x04, 0x08, 0x04},                                  // }~
};
constexpr int kGlyphW = 5, kGlyphH = 7, kAdvance = 6;

const Rgb kWhite{255, 255, 255};
const Rgb kBlack{0, 0, 0};
const Rgb kGrid{225, 225, 225};
const Rgb kFrame{60, 60, 60};

void requireRgb(const RgbImage& img, const char* what) {
  if (img.channels != 3 || img.width < 0 || img.height < 0 ||
      img.data.size() != static_cast<std::size_t>(img.width) * img.height * 3)
    throw std::invalid_argument(std::string(what) + ": needs a 3-channel RgbImage, got " +
                                std::to_string(img.width) + "x" + std::to_string(img.height) + "x" +
                                std::to_string(img.channels));
}

inline void put(RgbImage& img, int u, int v, Rgb c) {
  if (u < 0 || v < 0 || u >= img.width || v >= img.height) return;
  std::uint8_t* p = &img.data[img.index(u, v)];
  p[0] = c.r;
  p[1] = c.g;
  p[2] = c.b;
}

inline Rgb get(const RgbImage& img, int u, int v) {
  const std::uint8_t* p = &img.data[img.index(u, v)];
  return {p[0], p[1], p[2]};
}

Rect intersect(Rect a, Rect b) {
  const int x0 = std::max(a.x, b.x), y0 = std::max(a.y, b.y);
  const int x1 = std::min(a.x + a.w, b.x + b.w), y1 = std::min(a.y + a.h, b.y + b.h);
  return {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
}

Rect effectiveClip(const RgbImage& img, const std::optional<Rect>& clip) {
  const Rect whole{0, 0, img.width, img.height};
  return clip ? intersect(whole, *clip) : whole;
}

inline bool inside(const Rect& r, int u, int v) { return u >= r.x && v >= r.y && u < r.x + r.w && v < r.y + r.h; }

// Liang-Barsky: clips the segment to [xlo, xhi] x [ylo, yhi]; returns the kept parameter interval [t0, t1]
// of p(t) = p0 + t (p1 - p0), or false when nothing is left.
bool clipSegment(double x0, double y0, double x1, double y1, double xlo, double xhi, double ylo, double yhi,
                 double& t0, double& t1) {
  t0 = 0.0;
  t1 = 1.0;
  const double dx = x1 - x0, dy = y1 - y0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {x0 - xlo, xhi - x0, y0 - ylo, yhi - y0};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0.0) {
      if (r > t1) return false;
      t0 = std::max(t0, r);
    } else {
      if (r < t0) return false;
      t1 = std::min(t1, r);
    }
  }
  return t0 <= t1;
}

// Offsets of a round brush of diameter n pixels. Even diameters are centred on a pixel corner (offsets
// -n/2 .. n/2-1) so that a width-2 line really is two pixels wide, not three.
std::vector<std::pair<int, int>> brush(int n) {
  std::vector<std::pair<int, int>> out;
  const double r2 = (n / 2.0) * (n / 2.0);
  const double c = (n % 2 == 0) ? 0.5 : 0.0;
  const int lo = -(n / 2), hi = (n % 2 == 0) ? n / 2 - 1 : n / 2;
  for (int dy = lo; dy <= hi; ++dy)
    for (int dx = lo; dx <= hi; ++dx) {
      const double ex = dx + c, ey = dy + c;
      if (ex * ex + ey * ey <= r2 + 1e-9) out.emplace_back(dx, dy);
    }
  return out;
}

template <typename Fn>
void forEachTextPixel(const std::string& text, int scale, Fn&& fn) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char ch = static_cast<unsigned char>(text[i]);
    const int g = (ch >= 32 && ch <= 126) ? ch - 32 : '?' - 32;
    const int gx = static_cast<int>(i) * kAdvance * scale;
    for (int col = 0; col < kGlyphW; ++col) {
      const std::uint8_t bits = kFont[g][col];
      for (int row = 0; row < kGlyphH; ++row) {
        if (!(bits & (1u << row))) continue;
        for (int sy = 0; sy < scale; ++sy)
          for (int sx = 0; sx < scale; ++sx) fn(gx + col * scale + sx, row * scale + sy);
      }
    }
  }
}

bool finite(double v) { return std::isfinite(v); }

}  // namespace

// ---- pixels, blending, primitives -----------------------------------------------------------------------

Rgb getPixel(const RgbImage& img, int u, int v) {
  requireRgb(img, "getPixel");
  if (u < 0 || v < 0 || u >= img.width || v >= img.height)
    throw std::invalid_argument("getPixel: (" + std::to_string(u) + ", " + std::to_string(v) +
                                ") is outside the " + std::to_string(img.width) + "x" +
                                std::to_string(img.height) + " image");
  return get(img, u, v);
}

void setPixel(RgbImage& img, int u, int v, Rgb colour) {
  requireRgb(img, "setPixel");
  put(img, u, v, colour);
}

Rgb blend(Rgb under, Rgb over, double alpha) {
  const double a = std::clamp(alpha, 0.0, 1.0);
  auto mix = [a](std::uint8_t lo, std::uint8_t hi) {
    return static_cast<std::uint8_t>(std::lround((1.0 - a) * lo + a * hi));
  };
  return {mix(under.r, over.r), mix(under.g, over.g), mix(under.b, over.b)};
}

void blendPixel(RgbImage& img, int u, int v, Rgb colour, double alpha) {
  requireRgb(img, "blendPixel");
  if (u < 0 || v < 0 || u >= img.width || v >= img.height) return;
  put(img, u, v, blend(get(img, u, v), colour, alpha));
}

void fillRect(RgbImage& img, int x, int y, int w, int h, Rgb colour) {
  requireRgb(img, "fillRect");
  const Rect r = intersect({0, 0, img.width, img.height}, {x, y, w, h});
  for (int v = r.y; v < r.y + r.h; ++v)
    for (int u = r.x; u < r.x + r.w; ++u) put(img, u, v, colour);
}

void blendRect(RgbImage& img, int x, int y, int w, int h, Rgb colour, double alpha) {
  requireRgb(img, "blendRect");
  const Rect r = intersect({0, 0, img.width, img.height}, {x, y, w, h});
  for (int v = r.y; v < r.y + r.h; ++v)
    for (int u = r.x; u < r.x + r.w; ++u) put(img, u, v, blend(get(img, u, v), colour, alpha));
}

void drawRect(RgbImage& img, int x, int y, int w, int h, Rgb colour) {
  if (w <= 0 || h <= 0) return;
  fillRect(img, x, y, w, 1, colour);
  fillRect(img, x, y + h - 1, w, 1, colour);
  fillRect(img, x, y, 1, h, colour);
  fillRect(img, x + w - 1, y, 1, h, colour);
}

void drawLine(RgbImage& img, double x0, double y0, double x1, double y1, Rgb colour, double thickness,
              const std::optional<Rect>& clip) {
  requireRgb(img, "drawLine");
  if (!finite(x0) || !finite(y0) || !finite(x1) || !finite(y1)) return;
  const Rect c = effectiveClip(img, clip);
  if (c.w <= 0 || c.h <= 0) return;
  const int n = std::max(1, static_cast<int>(std::lround(thickness)));
  // Clip geometrically first (to the clip box grown by the brush) so that huge coordinates cannot make the
  // Bresenham loop walk millions of invisible pixels.
  const double grow = n / 2.0 + 1.0;
  double t0 = 0, t1 = 1;
  if (!clipSegment(x0, y0, x1, y1, c.x - grow, c.x + c.w - 1 + grow, c.y - grow, c.y + c.h - 1 + grow, t0, t1))
    return;
  const double dxd = x1 - x0, dyd = y1 - y0;
  int ax = static_cast<int>(std::lround(x0 + t0 * dxd)), ay = static_cast<int>(std::lround(y0 + t0 * dyd));
  const int bx = static_cast<int>(std::lround(x0 + t1 * dxd)), by = static_cast<int>(std::lround(y0 + t1 * dyd));
  const auto stamp = n > 1 ? brush(n) : std::vector<std::pair<int, int>>{{0, 0}};
  const int dx = std::abs(bx - ax), sx = ax < bx ? 1 : -1;
  const int dy = -std::abs(by - ay), sy = ay < by ? 1 : -1;
  int err = dx + dy;
  for (;;) {
    for (const auto& [ox, oy] : stamp)
      if (inside(c, ax + ox, ay + oy)) put(img, ax + ox, ay + oy, colour);
    if (ax == bx && ay == by) break;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      ax += sx;
    }
    if (e2 <= dx) {
      err += dx;
      ay += sy;
    }
  }
}

void drawCircle(RgbImage& img, double cx, double cy, double radius, Rgb colour, bool filled,
                const std::optional<Rect>& clip) {
  requireRgb(img, "drawCircle");
  if (!finite(cx) || !finite(cy) || !finite(radius) || radius < 0) return;
  const Rect c = effectiveClip(img, clip);
  const int u0 = static_cast<int>(std::floor(cx - radius - 1)), u1 = static_cast<int>(std::ceil(cx + radius + 1));
  const int v0 = static_cast<int>(std::floor(cy - radius - 1)), v1 = static_cast<int>(std::ceil(cy + radius + 1));
  const double r2 = radius * radius;
  // A pixel belongs to the outline when its centre lies within half a pixel of the circle.
  const double in2 = std::max(0.0, radius - 0.5) * std::max(0.0, radius - 0.5), out2 = (radius + 0.5) * (radius + 0.5);
  for (int v = std::max(v0, c.y); v <= std::min(v1, c.y + c.h - 1); ++v)
    for (int u = std::max(u0, c.x); u <= std::min(u1, c.x + c.w - 1); ++u) {
      const double d2 = (u - cx) * (u - cx) + (v - cy) * (v - cy);
      if (filled ? d2 <= r2 + 1e-9 : (d2 >= in2 && d2 < out2)) put(img, u, v, colour);
    }
}

// ---- text -----------------------------------------------------------------------------------------------

int textWidth(const std::string& text, int scale) {
  if (text.empty()) return 0;
  return (static_cast<int>(text.size()) * kAdvance - (kAdvance - kGlyphW)) * std::max(1, scale);
}

int textHeight(int scale) { return kGlyphH * std::max(1, scale); }

void drawText(RgbImage& img, int x, int y, const std::string& text, Rgb colour, int scale) {
  requireRgb(img, "drawText");
  forEachTextPixel(text, std::max(1, scale), [&](int hx, int hy) { put(img, x + hx, y + hy, colour); });
}

void drawTextVertical(RgbImage& img, int x, int y, const std::string& text, Rgb colour, int scale) {
  requireRgb(img, "drawTextVertical");
  const int w = textWidth(text, scale);
  forEachTextPixel(text, std::max(1, scale), [&](int hx, int hy) { put(img, x + hy, y + w - 1 - hx, colour); });
}

void drawLabel(RgbImage& img, int x, int y, const std::string& text, Rgb fg, Rgb bg, int scale, double bg_alpha,
               int pad) {
  requireRgb(img, "drawLabel");
  blendRect(img, x, y, textWidth(text, scale) + 2 * pad, textHeight(scale) + 2 * pad, bg, bg_alpha);
  drawText(img, x + pad, y + pad, text, fg, scale);
}

// ---- axes -----------------------------------------------------------------------------------------------

double niceStep(double lo, double hi, int target_count) {
  double span = std::abs(hi - lo);
  if (!finite(span) || span <= 0) span = std::max(1.0, std::abs(lo));
  const double raw = span / std::max(1, target_count);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  // Thresholds at the geometric means of neighbouring candidates pick the closest in ratio.
  const double nice = f < std::sqrt(2.0) ? 1.0 : f < std::sqrt(10.0) ? 2.0 : f < std::sqrt(50.0) ? 5.0 : 10.0;
  return nice * mag;
}

std::vector<double> niceTicks(double lo, double hi, int target_count) {
  if (!finite(lo) || !finite(hi)) return {};
  if (lo > hi) std::swap(lo, hi);
  const double step = niceStep(lo, hi, target_count);
  const double eps = step * 1e-9;
  std::vector<double> ticks;
  for (double k = std::ceil((lo - eps) / step); k * step <= hi + eps; k += 1.0) {
    double t = k * step;
    if (std::abs(t) < eps) t = 0.0;  // avoid -0 and 1e-17 leftovers from the multiplication
    ticks.push_back(t);
    if (ticks.size() > 1000) break;  // guards degenerate spans far below the step's precision
  }
  return ticks;
}

std::string formatTick(double value, double step) {
  int decimals = 0;
  if (step > 0 && finite(step)) decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 12);
  if (std::abs(value) < step * 1e-6) value = 0.0;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  std::string s(buf);
  if (s.find_first_not_of("-0.") == std::string::npos && s[0] == '-') s.erase(0, 1);
  return s;
}

// ---- line plots -----------------------------------------------------------------------------------------

Rgb seriesColour(std::size_t i) {
  // Okabe-Ito palette, reordered so the first few are the most distinct on white.
  static const Rgb kPalette[8] = {{0, 114, 178},  {213, 94, 0},   {0, 158, 115}, {204, 121, 167},
                                  {230, 159, 0},  {86, 180, 233}, {0, 0, 0},     {240, 228, 66}};
  return kPalette[i % 8];
}

namespace {

struct AxisRange {
  double lo, hi;
  std::vector<double> ticks;
};

// Unset ends come from the data and snap outward to the tick grid so the axis starts and ends on a label.
AxisRange resolveAxis(std::optional<double> set_lo, std::optional<double> set_hi, double data_lo, double data_hi,
                      int target, const char* axis) {
  if ((set_lo && !finite(*set_lo)) || (set_hi && !finite(*set_hi)))
    throw std::invalid_argument(std::string("plot: ") + axis + " limit is not finite");
  const bool have_data = data_lo <= data_hi;
  double lo = set_lo ? *set_lo : have_data ? data_lo : 0.0;
  double hi = set_hi ? *set_hi : have_data ? data_hi : 1.0;
  if (set_lo && set_hi && !(lo < hi))
    throw std::invalid_argument(std::string("plot: empty ") + axis + " range [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "]");
  if (!(lo < hi)) {
    // Constant data, or data entirely beyond the one set limit: open a span of 20% of the value (1 at 0).
    const double ref = set_lo ? lo : set_hi ? hi : lo;
    const double span = ref != 0.0 ? std::abs(ref) * 0.2 : 1.0;
    if (set_lo) hi = lo + span;
    else if (set_hi) lo = hi - span;
    else {
      lo -= span / 2;
      hi += span / 2;
    }
  }
  const double step = niceStep(lo, hi, target);
  if (!set_lo) lo = std::floor(lo / step + 1e-9) * step;
  if (!set_hi) hi = std::ceil(hi / step - 1e-9) * step;
  if (!(lo < hi)) {
    if (set_hi) lo = hi - step;
    else hi = lo + step;
  }
  AxisRange r{lo, hi, {}};
  // The ticks must use the step chosen above; recomputing on the widened span could change it.
  const double eps = step * 1e-9;
  for (double k = std::ceil((lo - eps) / step); k * step <= hi + eps && r.ticks.size() < 1000; k += 1.0)
    r.ticks.push_back(std::abs(k * step) < eps ? 0.0 : k * step);
  return r;
}

void dataRange(const std::vector<Series>& series, bool want_x, double& lo, double& hi) {
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  for (const auto& s : series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!finite(s.x[i]) || !finite(s.y[i])) continue;
      const double v = want_x ? s.x[i] : s.y[i];
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
}

double tickStep(const std::vector<double>& ticks, double lo, double hi) {
  return ticks.size() >= 2 ? ticks[1] - ticks[0] : niceStep(lo, hi, 5);
}

// Draws one series' polyline, breaking at non-finite points and clipping in data space so that
// out-of-range values leave the plot exactly at its frame.
void drawSeries(RgbImage& img, const PlotLayout& L, const Series& s) {
  const Rect area = L.area();
  const double w = std::max(1.0, s.width_px);
  const double dash_on = 3 * w + 4, dash_off = 2 * w + 2;
  double phase = 0;  // arc length along the polyline in pixels, so dashes continue across vertices
  auto ok = [&](std::size_t i) { return finite(s.x[i]) && finite(s.y[i]); };
  const double xlo = std::min(L.xmin, L.xmax), xhi = std::max(L.xmin, L.xmax);
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    if (!ok(i)) continue;
    const bool prev = i > 0 && ok(i - 1), next = i + 1 < s.x.size() && ok(i + 1);
    if (!prev) phase = 0;
    if (!prev && !next) {
      // Isolated sample between gaps: a dot, so that it does not vanish.
      if (s.x[i] >= xlo && s.x[i] <= xhi && s.y[i] >= L.ymin && s.y[i] <= L.ymax)
        drawLine(img, L.toPixelX(s.x[i]), L.toPixelY(s.y[i]), L.toPixelX(s.x[i]), L.toPixelY(s.y[i]), s.colour, w,
                 area);
      continue;
    }
    if (!next) continue;
    double t0, t1;
    const double X0 = s.x[i], Y0 = s.y[i], X1 = s.x[i + 1], Y1 = s.y[i + 1];
    const double px0 = L.toPixelX(X0), py0 = L.toPixelY(Y0), px1 = L.toPixelX(X1), py1 = L.toPixelY(Y1);
    const double len = std::hypot(px1 - px0, py1 - py0);
    if (clipSegment(X0, Y0, X1, Y1, xlo, xhi, L.ymin, L.ymax, t0, t1)) {
      const double ax = px0 + t0 * (px1 - px0), ay = py0 + t0 * (py1 - py0);
      const double bx = px0 + t1 * (px1 - px0), by = py0 + t1 * (py1 - py0);
      if (!s.dashed) {
        drawLine(img, ax, ay, bx, by, s.colour, w, area);
      } else {
        const double period = dash_on + dash_off;
        double d = t0 * len;
        const double end = t1 * len;
        while (d < end) {
          const double m = std::fmod(phase + d, period);
          const bool on = m < dash_on;
          const double run = std::min(end - d, on ? dash_on - m : period - m);
          if (on && len > 0) {
            const double u0 = d / len, u1 = (d + run) / len;
            drawLine(img, px0 + u0 * (px1 - px0), py0 + u0 * (py1 - py0), px0 + u1 * (px1 - px0),
                     py0 + u1 * (py1 - py0), s.colour, w, area);
          }
          d += std::max(run, 1e-6);
        }
      }
    }
    phase += len;
  }
  if (s.marker_px > 0)
    for (std::size_t i = 0; i < s.x.size(); ++i)
      if (ok(i) && s.x[i] >= xlo && s.x[i] <= xhi && s.y[i] >= L.ymin && s.y[i] <= L.ymax)
        drawCircle(img, L.toPixelX(s.x[i]), L.toPixelY(s.y[i]), s.marker_px / 2.0, s.colour, true, area);
}

}  // namespace

PlotLayout computePlotLayout(const PlotSpec& spec, const std::vector<Series>& series) {
  for (const auto& s : series)
    if (s.x.size() != s.y.size())
      throw std::invalid_argument("plot: series '" + s.name + "' has " + std::to_string(s.x.size()) + " x and " +
                                  std::to_string(s.y.size()) + " y values");
  PlotLayout L;
  L.font_scale = spec.font_scale > 0 ? spec.font_scale : std::max(1, std::min(spec.width, spec.height) / 400);
  const int s = L.font_scale, pad = 8 * s, tick_len = 4 * s, gap = 4 * s, th = textHeight(s);

  L.top = pad + (spec.title.empty() ? 0 : textHeight(2 * s) + gap);
  L.bottom = spec.height - 1 - (pad + (spec.xlabel.empty() ? 0 : th + gap) + th + gap + tick_len);
  if (L.bottom - L.top < 20)
    throw std::invalid_argument("plot: " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                                " is too small for the axes");

  double lo, hi;
  dataRange(series, false, lo, hi);
  const int ytarget = std::clamp((L.bottom - L.top) / (50 * s), 2, 10);
  const AxisRange ya = resolveAxis(spec.ymin, spec.ymax, lo, hi, ytarget, "y");
  L.ymin = ya.lo;
  L.ymax = ya.hi;
  L.yticks = ya.ticks;
  const double ystep = tickStep(L.yticks, L.ymin, L.ymax);
  int ylabel_w = 0;
  for (double t : L.yticks) ylabel_w = std::max(ylabel_w, textWidth(formatTick(t, ystep), s));

  L.left = pad + (spec.ylabel.empty() ? 0 : th + gap) + ylabel_w + gap + tick_len;
  dataRange(series, true, lo, hi);
  // The x range is needed for the right margin (half of the last label may stick out), so resolve it with a
  // provisional width first; the tick count barely depends on the few pixels of that margin.
  const int right_guess = spec.width - 1 - pad - 3 * kAdvance * s;
  const int xtarget = std::clamp((right_guess - L.left) / (80 * s), 2, 12);
  const AxisRange xa = resolveAxis(spec.xmin, spec.xmax, lo, hi, xtarget, "x");
  L.xmin = xa.lo;
  L.xmax = xa.hi;
  L.xticks = xa.ticks;
  const double xstep = tickStep(L.xticks, L.xmin, L.xmax);
  const int last_w = L.xticks.empty() ? 0 : textWidth(formatTick(L.xticks.back(), xstep), s);
  L.right = spec.width - 1 - std::max(pad, last_w / 2 + gap);
  if (L.right - L.left < 20)
    throw std::invalid_argument("plot: " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                                " is too small for the axes");
  return L;
}

RgbImage renderLinePlot(const PlotSpec& spec, const std::vector<Series>& series) {
  const PlotLayout L = computePlotLayout(spec, series);
  const int s = L.font_scale, gap = 4 * s, tick_len = 4 * s, th = textHeight(s);
  RgbImage img(spec.width, spec.height, 3, 255);
  const Rect area = L.area();

  // Grid first, so data and frame stay on top of it.
  for (double t : L.xticks) {
    const int u = static_cast<int>(std::lround(L.toPixelX(t)));
    fillRect(img, u, L.top, 1, L.bottom - L.top + 1, kGrid);
  }
  for (double t : L.yticks) {
    const int v = static_cast<int>(std::lround(L.toPixelY(t)));
    fillRect(img, L.left, v, L.right - L.left + 1, 1, kGrid);
  }

  // Frame before the data: points on the limits (and values truncated at them) stay visible on the border.
  drawRect(img, L.left, L.top, L.right - L.left + 1, L.bottom - L.top + 1, kFrame);
  for (const auto& ser : series) drawSeries(img, L, ser);

  const double xstep = tickStep(L.xticks, L.xmin, L.xmax), ystep = tickStep(L.yticks, L.ymin, L.ymax);
  for (double t : L.xticks) {
    const int u = static_cast<int>(std::lround(L.toPixelX(t)));
    fillRect(img, u, L.bottom + 1, 1, tick_len, kFrame);
    const std::string lab = formatTick(t, xstep);
    drawText(img, u - textWidth(lab, s) / 2, L.bottom + 1 + tick_len + gap, lab, kBlack, s);
  }
  for (double t : L.yticks) {
    const int v = static_cast<int>(std::lround(L.toPixelY(t)));
    fillRect(img, L.left - tick_len, v, tick_len, 1, kFrame);
    const std::string lab = formatTick(t, ystep);
    drawText(img, L.left - tick_len - gap - textWidth(lab, s), v - th / 2, lab, kBlack, s);
  }

  if (!spec.title.empty())
    drawText(img, (spec.width - textWidth(spec.title, 2 * s)) / 2, 8 * s, spec.title, kBlack, 2 * s);
  if (!spec.xlabel.empty())
    drawText(img, (L.left + L.right - textWidth(spec.xlabel, s)) / 2, spec.height - 8 * s - th, spec.xlabel,
             kBlack, s);
  if (!spec.ylabel.empty())
    drawTextVertical(img, 8 * s, (L.top + L.bottom - textWidth(spec.ylabel, s)) / 2, spec.ylabel, kBlack, s);

  if (spec.legend) {
    std::vector<const Series*> named;
    for (const auto& ser : series)
      if (!ser.name.empty()) named.push_back(&ser);
    if (!named.empty()) {
      const int sample = 24 * s, lpad = 6 * s;
      int name_w = 0, row_h = th + 4 * s;
      for (const Series* ser : named) {
        name_w = std::max(name_w, textWidth(ser->name, s));
        row_h = std::max(row_h, static_cast<int>(std::lround(ser->width_px)) + 4 * s);
      }
      const int bw = lpad + sample + gap + name_w + lpad, bh = 2 * lpad + row_h * static_cast<int>(named.size());
      const int m = 6 * s;
      const Rect corners[4] = {{L.right - m - bw, L.top + m, bw, bh},
                               {L.left + m, L.top + m, bw, bh},
                               {L.right - m - bw, L.bottom - m - bh, bw, bh},
                               {L.left + m, L.bottom - m - bh, bw, bh}};
      // Put the legend where it hides the fewest data pixels (anything that is neither paper nor grid).
      int best = 0;
      long best_count = -1;
      for (int k = 0; k < 4; ++k) {
        const Rect r = intersect(corners[k], area);
        long count = 0;
        for (int v = r.y; v < r.y + r.h; ++v)
          for (int u = r.x; u < r.x + r.w; ++u) {
            const Rgb p = get(img, u, v);
            if (p != kWhite && p != kGrid) ++count;
          }
        if (best_count < 0 || count < best_count) {
          best = k;
          best_count = count;
        }
      }
      const Rect b = corners[best];
      blendRect(img, b.x, b.y, b.w, b.h, kWhite, 0.85);
      drawRect(img, b.x, b.y, b.w, b.h, Rgb{160, 160, 160});
      for (std::size_t k = 0; k < named.size(); ++k) {
        const int cy = b.y + lpad + static_cast<int>(k) * row_h + row_h / 2;
        Series sample_line = *named[k];
        sample_line.marker_px = 0;
        PlotLayout sl;  // a tiny layout whose data units are pixels, to reuse the dash logic
        sl.left = b.x + lpad;
        sl.right = b.x + lpad + sample;
        sl.top = cy - row_h / 2;
        sl.bottom = cy + row_h / 2;
        sl.xmin = sl.left;
        sl.xmax = sl.right;
        sl.ymin = -(sl.bottom - sl.top) / 2.0;
        sl.ymax = (sl.bottom - sl.top) / 2.0;
        sample_line.x = {static_cast<double>(sl.left), static_cast<double>(sl.right)};
        sample_line.y = {0.0, 0.0};
        drawSeries(img, sl, sample_line);
        if (named[k]->marker_px > 0)
          drawCircle(img, (sl.left + sl.right) / 2.0, cy, named[k]->marker_px / 2.0, named[k]->colour);
        drawText(img, b.x + lpad + sample + gap, cy - th / 2, named[k]->name, kBlack, s);
      }
    }
  }
  return img;
}

void writeLinePlot(const std::string& path, const PlotSpec& spec, const std::vector<Series>& series) {
  writePngRgb(path, renderLinePlot(spec, series));
}

// ---- pictures -------------------------------------------------------------------------------------------

RgbImage renderPanels(const std::vector<RgbImage>& images, int columns, const std::vector<std::string>& captions,
                      int caption_scale) {
  if (images.empty()) throw std::invalid_argument("renderPanels: no images");
  if (columns < 1) throw std::invalid_argument("renderPanels: columns must be >= 1, got " + std::to_string(columns));
  const int s = std::max(1, caption_scale), pad = 8 * s, gap = 4 * s;
  const int n = static_cast<int>(images.size());
  const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  auto caption = [&](int i) -> const std::string* {
    const auto k = static_cast<std::size_t>(i);
    return k < captions.size() && !captions[k].empty() ? &captions[k] : nullptr;
  };
  // Per-column widths and per-row heights, so one large plot does not blow up every cell.
  std::vector<int> col_w(static_cast<std::size_t>(cols), 0), row_h(static_cast<std::size_t>(rows), 0);
  for (int i = 0; i < n; ++i) {
    const RgbImage& im = images[static_cast<std::size_t>(i)];
    if (im.channels != 1 && im.channels != 3 && im.channels != 4)
      throw std::invalid_argument("renderPanels: image " + std::to_string(i) + " has " +
                                  std::to_string(im.channels) + " channels");
    int w = im.width, h = im.height;
    if (const std::string* c = caption(i)) {
      w = std::max(w, textWidth(*c, s));
      h += gap + textHeight(s);
    }
    auto& cw = col_w[static_cast<std::size_t>(i % cols)];
    auto& rh = row_h[static_cast<std::size_t>(i / cols)];
    cw = std::max(cw, w);
    rh = std::max(rh, h);
  }
  std::vector<int> col_x(static_cast<std::size_t>(cols)), row_y(static_cast<std::size_t>(rows));
  int total_w = pad, total_h = pad;
  for (int c = 0; c < cols; ++c) {
    col_x[static_cast<std::size_t>(c)] = total_w;
    total_w += col_w[static_cast<std::size_t>(c)] + pad;
  }
  for (int r = 0; r < rows; ++r) {
    row_y[static_cast<std::size_t>(r)] = total_h;
    total_h += row_h[static_cast<std::size_t>(r)] + pad;
  }
  RgbImage out(total_w, total_h, 3, 255);
  for (int i = 0; i < n; ++i) {
    const RgbImage& im = images[static_cast<std::size_t>(i)];
    const int cx = col_x[static_cast<std::size_t>(i % cols)], cw = col_w[static_cast<std::size_t>(i % cols)];
    const int oy = row_y[static_cast<std::size_t>(i / cols)], ox = cx + (cw - im.width) / 2;
    for (int v = 0; v < im.height; ++v)
      for (int u = 0; u < im.width; ++u) {
        const std::uint8_t* p = &im.data[im.index(u, v)];
        put(out, ox + u, oy + v, im.channels == 1 ? Rgb{p[0], p[0], p[0]} : Rgb{p[0], p[1], p[2]});
      }
    if (const std::string* c = caption(i))
      drawText(out, cx + (cw - textWidth(*c, s)) / 2, oy + im.height + gap, *c, kBlack, s);
  }
  return out;
}

namespace {
std::uint8_t unit8(double v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); }
}  // namespace

Rgb colourMap(double t) {
  t = finite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
  // Degree-6 least-squares fit of matplotlib's viridis (public-domain coefficients by Matt Zucker).
  const double r = 0.2777273272234177 +
                   t * (0.1050930431085774 +
                        t * (-0.3308618287255563 +
                             t * (-4.634230498983486 + t * (6.228269936347081 + t * (4.776384997670288 + t * -5.435455855934631)))));
  const double g = 0.005407344544966578 +
                   t * (1.404613529898575 +
                        t * (0.214847559468213 +
                             t * (-5.799100973351585 + t * (14.17993336680509 + t * (-13.74514537774601 + t * 4.645852612178535)))));
  const double b = 0.3340998053353061 +
                   t * (1.384590162594685 +
                        t * (0.09509516302823659 +
                             t * (-19.33244095627987 + t * (56.69055260068105 + t * (-65.35303263337234 + t * 26.3124352495832)))));
  return {unit8(r), unit8(g), unit8(b)};
}

Rgb turboMap(double t) {
  t = finite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
  // Degree-5 polynomial approximation of turbo (Anton Mikhailov, Google, Apache-2.0).
  const double r = 0.13572138 + t * (4.61539260 + t * (-42.66032258 + t * (132.13108234 + t * (-152.94239396 + t * 59.28637943))));
  const double g = 0.09140261 + t * (2.19418839 + t * (4.84296658 + t * (-14.18503333 + t * (4.27729857 + t * 2.82956604))));
  const double b = 0.10667330 + t * (12.64194608 + t * (-60.58204836 + t * (110.36276771 + t * (-89.90310912 + t * 27.34824973))));
  return {unit8(r), unit8(g), unit8(b)};
}

RgbImage depthToRgb(const DepthImage& depth, double depth_scale, double zmin_m, double zmax_m) {
  if (depth.channels != 1) throw std::invalid_argument("depthToRgb: depth image must have 1 channel");
  if (!(depth_scale > 0) || !finite(depth_scale)) throw std::invalid_argument("depthToRgb: depth_scale must be > 0");
  if (!(zmax_m > zmin_m)) throw std::invalid_argument("depthToRgb: need zmax_m > zmin_m");
  RgbImage out(depth.width, depth.height, 3, 0);
  // 65536 possible raw values: a lookup table keeps large images cheap.
  std::vector<Rgb> lut(65536);
  for (std::size_t v = 1; v < lut.size(); ++v) lut[v] = colourMap((v / depth_scale - zmin_m) / (zmax_m - zmin_m));
  lut[0] = kBlack;
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) put(out, u, v, lut[depth.at(u, v)]);
  return out;
}

RgbImage labelsToRgb(const LabelImage& labels) {
  if (labels.channels != 1) throw std::invalid_argument("labelsToRgb: label image must have 1 channel");
  RgbImage out(labels.width, labels.height, 3, 0);
  for (int v = 0; v < labels.height; ++v)
    for (int u = 0; u < labels.width; ++u) {
      Rgb c{255, 0, 255};
      switch (labels.at(u, v)) {
        case kNoReading: c = kBlack; break;
        case kWall: c = Rgb{170, 170, 170}; break;
        case kObstacle: c = Rgb{220, 40, 40}; break;
        case kOther: c = Rgb{50, 90, 220}; break;
        default: break;
      }
      put(out, u, v, c);
    }
  return out;
}

}  // namespace demoseg::io

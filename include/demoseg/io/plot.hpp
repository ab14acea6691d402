#pragma once
// Software rendering of line plots, captions and depth/label pictures into RgbImage, so benchmarks can write
// figures (Fig. 9: per-frame plane displacement and segmentation index) as PNG without any plotting library.
// Drawing is exact-colour (no anti-aliasing): a series' pixels carry exactly its colour, which keeps the
// output byte-deterministic and lets tests find a series by colour.
//
// Pixel convention: pixel (u, v) has its centre at the integer coordinate (u, v); a double coordinate is
// drawn at the pixel std::lround(coordinate). Every drawing function clips to the image (and to `clip`,
// when given); all of them require a 3-channel image and throw std::invalid_argument otherwise.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "demoseg/core/image.hpp"

namespace demoseg::io {

struct Rgb {
  std::uint8_t r, g, b;
};

inline bool operator==(Rgb a, Rgb b) { return a.r == b.r && a.g == b.g && a.b == b.b; }
inline bool operator!=(Rgb a, Rgb b) { return !(a == b); }

/// Half-open pixel rectangle [x, x + w) x [y, y + h).
struct Rect {
  int x = 0, y = 0, w = 0, h = 0;
};

// ---- pixels, blending, primitives -----------------------------------------------------------------------

/// Colour of pixel (u, v); the image must be 3-channel and (u, v) inside it.
Rgb getPixel(const RgbImage& img, int u, int v);
/// Sets one pixel; silently ignores pixels outside the image.
void setPixel(RgbImage& img, int u, int v, Rgb colour);
/// (1 - alpha) * under + alpha * over, per channel, rounded; alpha is clamped to [0, 1].
Rgb blend(Rgb under, Rgb over, double alpha);
void blendPixel(RgbImage& img, int u, int v, Rgb colour, double alpha);

void fillRect(RgbImage& img, int x, int y, int w, int h, Rgb colour);
void blendRect(RgbImage& img, int x, int y, int w, int h, Rgb colour, double alpha);
/// One-pixel outline of [x, x + w) x [y, y + h).
void drawRect(RgbImage& img, int x, int y, int w, int h, Rgb colour);

/// Bresenham line between the rounded end points. thickness <= 1 draws one-pixel lines; a thicker line stamps
/// a round brush of diameter round(thickness) at every step (round caps and joins, so polylines close up).
void drawLine(RgbImage& img, double x0, double y0, double x1, double y1, Rgb colour, double thickness = 1.0,
              const std::optional<Rect>& clip = std::nullopt);
/// Circle of the given radius around (cx, cy): filled disc or one-pixel outline.
void drawCircle(RgbImage& img, double cx, double cy, double radius, Rgb colour, bool filled = true,
                const std::optional<Rect>& clip = std::nullopt);

// ---- text (built-in 5x7 font, ASCII 32..126; other bytes are drawn as '?') -----------------------------

/// Glyphs are 5x7 pixels on a 6-pixel advance, each font pixel a scale x scale block. The text box of a
/// single line is textWidth x textHeight with its top-left corner at (x, y); the last glyph's trailing gap
/// is not part of the box. No line breaks: '\n' is drawn as '?'.
int textWidth(const std::string& text, int scale = 1);
int textHeight(int scale = 1);
void drawText(RgbImage& img, int x, int y, const std::string& text, Rgb colour, int scale = 1);
/// Text rotated 90 degrees counter-clockwise (reads bottom to top, as a y-axis label); its box is
/// textHeight wide and textWidth tall with top-left corner (x, y).
void drawTextVertical(RgbImage& img, int x, int y, const std::string& text, Rgb colour, int scale = 1);
/// Text on a (blended) background box with `pad` pixels around it, for annotating pictures.
void drawLabel(RgbImage& img, int x, int y, const std::string& text, Rgb fg, Rgb bg, int scale = 1,
               double bg_alpha = 0.75, int pad = 2);

// ---- axes -----------------------------------------------------------------------------------------------

/// Step of the form {1, 2, 5} x 10^k closest to (hi - lo) / target_count (target_count >= 1).
double niceStep(double lo, double hi, int target_count);
/// Multiples of niceStep(lo, hi, target_count) that lie in [lo, hi] (with a tolerance of 1e-9 steps).
std::vector<double> niceTicks(double lo, double hi, int target_count = 6);
/// Tick label with just enough decimals for `step` ("0.5", "1000", never "-0").
std::string formatTick(double value, double step);

// ---- line plots -----------------------------------------------------------------------------------------

struct Series {
  std::string name;  ///< legend entry; unnamed series are left out of the legend
  std::vector<double> x, y;  ///< equal sizes; a NaN/inf x or y breaks the line (the paper's missing frames)
  Rgb colour{0, 0, 0};
  bool dashed = false;
  double width_px = 2;
  double marker_px = 0;  ///< > 0: filled circle of this diameter at each finite point
};

struct PlotSpec {
  std::string title, xlabel, ylabel;
  int width = 800, height = 450;
  /// Unset limits come from the finite data and are widened to the enclosing nice ticks; set limits are
  /// used as they are and values beyond them are clipped at the plot frame (the paper's Fig. 9 truncation).
  std::optional<double> ymin, ymax, xmin, xmax;
  bool legend = true;
  int font_scale = 0;  ///< 0 = automatic: max(1, min(width, height) / 400)
};

/// Where the data lands. The plot area is the pixel columns left..right and rows top..bottom (inclusive);
/// x = xmin maps to column `left`, x = xmax to `right`, y = ymin to row `bottom`, y = ymax to row `top`,
/// linearly in between. The frame is drawn on the area's border pixels.
struct PlotLayout {
  int left = 0, top = 0, right = 0, bottom = 0;
  double xmin = 0, xmax = 1, ymin = 0, ymax = 1;
  std::vector<double> xticks, yticks;
  int font_scale = 1;

  double toPixelX(double x) const { return left + (x - xmin) / (xmax - xmin) * (right - left); }
  double toPixelY(double y) const { return bottom - (y - ymin) / (ymax - ymin) * (bottom - top); }
  Rect area() const { return {left, top, right - left + 1, bottom - top + 1}; }
};

/// The layout renderLinePlot uses for these inputs. Throws std::invalid_argument on mismatched x/y sizes,
/// a too small picture or an empty explicit range (min >= max).
PlotLayout computePlotLayout(const PlotSpec& spec, const std::vector<Series>& series);
/// White picture with title, axis labels, grid at the ticks, tick labels, frame, the series (drawn in order,
/// later ones on top) and a legend in the plot-area corner that covers the fewest data pixels.
RgbImage renderLinePlot(const PlotSpec& spec, const std::vector<Series>& series);
void writeLinePlot(const std::string& path, const PlotSpec& spec, const std::vector<Series>& series);

/// Distinct, colour-blind-friendly colours for series i = 0, 1, ... (cycles after 8).
Rgb seriesColour(std::size_t i);

// ---- pictures -------------------------------------------------------------------------------------------

/// Grid of `columns` cells on white, row-major, 8 * caption_scale pixels apart. A column is as wide as its
/// widest image or caption, a row as tall as its tallest image plus caption; each image sits at the top of
/// its cell, centred horizontally, with its caption right below. Captions may be fewer than images (or
/// empty). 1-channel images are shown as gray, 4-channel ones drop alpha. Throws on no images or columns < 1.
RgbImage renderPanels(const std::vector<RgbImage>& images, int columns, const std::vector<std::string>& captions,
                      int caption_scale = 1);

/// Perceptual colour map (polynomial approximation of viridis): t = 0 dark violet .. 1 yellow, luminance
/// strictly increasing; t is clamped to [0, 1].
Rgb colourMap(double t);
/// Rainbow-like map (polynomial approximation of Google's turbo) for when contrast matters more than order.
Rgb turboMap(double t);
/// Depth in metres (value / depth_scale) mapped with colourMap from zmin_m (t = 0) to zmax_m (t = 1),
/// clamped; 0 (no reading) is black.
RgbImage depthToRgb(const DepthImage& depth, double depth_scale, double zmin_m, double zmax_m);
/// Dataset label codes as colours: no reading black, wall gray, obstacle red, other blue, unknown magenta.
RgbImage labelsToRgb(const LabelImage& labels);

}  // namespace demoseg::io

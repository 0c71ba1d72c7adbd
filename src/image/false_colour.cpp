// False colour and the legend's bitmap font.
#include "image/false_colour.h"

#include <stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace rt {

namespace {

/// A 3x5 glyph: five rows, top first, bit 2 = left column.
struct Glyph {
    char c;
    std::uint8_t rows[5];
};

constexpr Glyph font[] = {
    {'0', {7, 5, 5, 5, 7}}, {'1', {2, 6, 2, 2, 7}}, {'2', {7, 1, 7, 4, 7}}, {'3', {7, 1, 7, 1, 7}},
    {'4', {5, 5, 7, 1, 1}}, {'5', {7, 4, 7, 1, 7}}, {'6', {7, 4, 7, 5, 7}}, {'7', {7, 1, 1, 1, 1}},
    {'8', {7, 5, 7, 5, 7}}, {'9', {7, 5, 7, 1, 7}}, {'.', {0, 0, 0, 0, 2}}, {'-', {0, 0, 7, 0, 0}},
    {'+', {0, 2, 7, 2, 0}}, {'/', {1, 1, 2, 4, 4}}, {'(', {2, 4, 4, 4, 2}}, {')', {2, 1, 1, 1, 2}},
    {':', {0, 2, 0, 2, 0}}, {',', {0, 0, 0, 2, 4}}, {'%', {5, 1, 2, 4, 5}}, {'=', {0, 7, 0, 7, 0}},
    {' ', {0, 0, 0, 0, 0}}, {'_', {0, 0, 0, 0, 7}},
    {'a', {2, 5, 7, 5, 5}}, {'b', {6, 5, 6, 5, 6}}, {'c', {3, 4, 4, 4, 3}}, {'d', {6, 5, 5, 5, 6}},
    {'e', {7, 4, 6, 4, 7}}, {'f', {7, 4, 6, 4, 4}}, {'g', {3, 4, 5, 5, 3}}, {'h', {5, 5, 7, 5, 5}},
    {'i', {7, 2, 2, 2, 7}}, {'j', {1, 1, 1, 5, 2}}, {'k', {5, 5, 6, 5, 5}}, {'l', {4, 4, 4, 4, 7}},
    {'m', {5, 7, 7, 5, 5}}, {'n', {6, 5, 5, 5, 5}}, {'o', {2, 5, 5, 5, 2}}, {'p', {6, 5, 6, 4, 4}},
    {'q', {2, 5, 5, 6, 3}}, {'r', {6, 5, 6, 5, 5}}, {'s', {3, 4, 2, 1, 6}}, {'t', {7, 2, 2, 2, 2}},
    {'u', {5, 5, 5, 5, 7}}, {'v', {5, 5, 5, 5, 2}}, {'w', {5, 5, 7, 7, 5}}, {'x', {5, 5, 2, 5, 5}},
    {'y', {5, 5, 2, 2, 2}}, {'z', {7, 1, 2, 4, 7}},
};

constexpr Glyph unknown_glyph = {'?', {7, 5, 5, 5, 7}};

const Glyph& glyph(char c) {
    const char lower = (c >= 'A' && c <= 'Z') ? char(c - 'A' + 'a') : c;
    for (const Glyph& g : font)
        if (g.c == lower) return g;
    return unknown_glyph;
}

void fill(Rgb8Image& canvas, int x0, int y0, int w, int h, const std::uint8_t rgb[3]) {
    for (int y = std::max(0, y0); y < std::min(canvas.height, y0 + h); ++y)
        for (int x = std::max(0, x0); x < std::min(canvas.width, x0 + w); ++x)
            std::copy(rgb, rgb + 3, canvas.rgb.begin() + 3 * (std::ptrdiff_t(y) * canvas.width + x));
}

void append_bytes(void* context, void* data, int size) {
    auto* out = static_cast<std::vector<std::uint8_t>*>(context);
    const auto* first = static_cast<const std::uint8_t*>(data);
    out->insert(out->end(), first, first + size);
}

}  // namespace

void viridis(double t, std::uint8_t out[3]) {
    // Stops at t = 0, 1/8, ..., 1 of matplotlib's viridis.
    static constexpr std::uint8_t stops[9][3] = {{68, 1, 84},    {71, 44, 122},  {59, 81, 139},
                                                 {44, 113, 142}, {33, 144, 141}, {39, 173, 129},
                                                 {92, 200, 99},  {170, 220, 50}, {253, 231, 37}};
    t = std::isnan(t) ? 0.0 : std::clamp(t, 0.0, 1.0) * 8.0;
    const int i = std::min(7, int(t));
    const double f = t - i;
    for (int c = 0; c < 3; ++c)
        out[c] = std::uint8_t(std::lround(stops[i][c] + f * (int(stops[i + 1][c]) - int(stops[i][c]))));
}

void value_range(const GreyImage& image, double& lo, double& hi) {
    lo = std::numeric_limits<double>::infinity();
    hi = -lo;
    for (float v : image.values) {
        if (!std::isfinite(v)) continue;
        lo = std::min(lo, double(v));
        hi = std::max(hi, double(v));
    }
    if (lo > hi) lo = hi = 0;
}

std::string legend_number(double v) {
    char buf[32];
    if (v == std::floor(v) && std::abs(v) < 1e7) std::snprintf(buf, sizeof buf, "%.0f", v);
    else std::snprintf(buf, sizeof buf, "%.3g", v);
    return buf;
}

int text_width(const std::string& text, int scale) { return text.empty() ? 0 : int(text.size()) * 4 * scale - scale; }

int draw_text(Rgb8Image& canvas, int x, int y, const std::string& text, int scale, const std::uint8_t rgb[3]) {
    for (char c : text) {
        const Glyph& g = glyph(c);
        for (int row = 0; row < 5; ++row)
            for (int col = 0; col < 3; ++col)
                if ((g.rows[row] >> (2 - col)) & 1) fill(canvas, x + col * scale, y + row * scale, scale, scale, rgb);
        x += 4 * scale;
    }
    return x;
}

Rgb8Image false_colour(const GreyImage& image, const std::string& caption) {
    double lo = 0, hi = 0;
    value_range(image, lo, hi);
    const std::string lo_text = legend_number(lo), hi_text = legend_number(hi);
    const int scale = image.width >= 256 ? 2 : 1;
    const int margin = 2 * scale, glyph_h = 5 * scale, bar_h = 6 * scale;
    const int legend_w = std::max(text_width(caption, scale), text_width(lo_text + "  " + hi_text, scale));
    Rgb8Image canvas;
    canvas.width = std::max({image.width, legend_w + 2 * margin, 48});
    const int band = margin + glyph_h + margin + bar_h + margin + glyph_h + margin;
    canvas.height = image.height + band;
    canvas.rgb.assign(std::size_t(canvas.width) * std::size_t(canvas.height) * 3, 32);

    const double span = hi - lo;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            const float v = image.values[std::size_t(y) * std::size_t(image.width) + std::size_t(x)];
            std::uint8_t* out = canvas.rgb.data() + 3 * (std::size_t(y) * std::size_t(canvas.width) + std::size_t(x));
            if (!std::isfinite(v)) {
                out[0] = 255, out[1] = 0, out[2] = 255;
            } else {
                viridis(span > 0 ? (double(v) - lo) / span : 0.0, out);
            }
        }
    }
    const std::uint8_t white[3] = {230, 230, 230};
    int y = image.height + margin;
    draw_text(canvas, margin, y, caption, scale, white);
    y += glyph_h + margin;
    const int bar_w = canvas.width - 2 * margin;
    for (int x = 0; x < bar_w; ++x) {
        std::uint8_t c[3];
        viridis(bar_w > 1 ? double(x) / double(bar_w - 1) : 0.0, c);
        fill(canvas, margin + x, y, 1, bar_h, c);
    }
    y += bar_h + margin;
    draw_text(canvas, margin, y, lo_text, scale, white);
    draw_text(canvas, canvas.width - margin - text_width(hi_text, scale), y, hi_text, scale, white);
    return canvas;
}

std::vector<std::uint8_t> encode_png(const Rgb8Image& image) {
    std::vector<std::uint8_t> out;
    if (stbi_write_png_to_func(append_bytes, &out, image.width, image.height, 3, image.rgb.data(), image.width * 3) ==
        0)
        out.clear();
    return out;
}

}  // namespace rt

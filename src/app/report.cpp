// The --report page: HTML, CSS and a small script, filled from the run's stats document.
#include "app/report.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "core/error.h"
#include "image/atomic_file.h"
#include "image/false_colour.h"

namespace rt::app {

namespace {

/// Text safe inside HTML elements and attribute values.
std::string escape_html(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            default: out += c;
        }
    }
    return out;
}

/// JSON safe inside <script>: "</" could close the element, so every '<' is escaped.
std::string escape_script(const std::string& json) {
    std::string out;
    for (char c : json) {
        if (c == '<') out += "\\u003c";
        else out += c;
    }
    return out;
}

/// Draws the page from the stats JSON. Every figure shown carries its exact value in a
/// data-value attribute (what tests compare with the stats file); the text is rounded.
constexpr const char* script = R"JS(
"use strict";
const stats = JSON.parse(document.getElementById("stats").textContent);
const svgNS = "http://www.w3.org/2000/svg";
function el(tag, attrs, text) {
  const e = document.createElement(tag);
  for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
  if (text !== undefined) e.textContent = text;
  return e;
}
function fmt(v) {
  if (typeof v !== "number") return String(v);
  return Number.isInteger(v) ? v.toLocaleString("en-US") : v.toPrecision(4);
}
function cell(key, v) { return el("td", {"data-key": key, "data-value": String(v)}, fmt(v)); }
function table(id, head, rows) {
  const t = el("table", {id: id});
  const tr = el("tr");
  for (const h of head) tr.appendChild(el("th", {}, h));
  t.appendChild(tr);
  for (const r of rows) {
    const row = el("tr");
    for (const c of r) row.appendChild(c instanceof Node ? c : el("td", {}, c));
    t.appendChild(row);
  }
  return t;
}
function barChart(id, title, labels, values, max, unit) {
  const w = 420, h = 180, left = 50, bottom = 30, top = 24;
  const svg = document.createElementNS(svgNS, "svg");
  svg.setAttribute("id", id); svg.setAttribute("width", w); svg.setAttribute("height", h);
  const add = (tag, attrs, text) => {
    const e = document.createElementNS(svgNS, tag);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    svg.appendChild(e);
    return e;
  };
  add("text", {x: w / 2, y: 16, "text-anchor": "middle", class: "title"}, title);
  const n = Math.max(values.length, 1), slot = (w - left - 10) / n, plotH = h - top - bottom;
  const top_value = max > 0 ? max : 1;
  add("line", {x1: left, y1: h - bottom, x2: w - 10, y2: h - bottom, stroke: "#888"});
  add("text", {x: left - 4, y: top + 4, "text-anchor": "end"}, fmt(top_value) + unit);
  add("text", {x: left - 4, y: h - bottom, "text-anchor": "end"}, "0");
  values.forEach((v, i) => {
    const bh = plotH * v / top_value;
    add("rect", {x: left + i * slot + slot * 0.15, y: h - bottom - bh, width: slot * 0.7, height: bh,
                 fill: "#3b528b", "data-value": String(v)});
    add("text", {x: left + i * slot + slot / 2, y: h - bottom + 14, "text-anchor": "middle"}, labels[i]);
  });
  return svg;
}
const main = document.getElementById("main");
main.appendChild(el("h2", {}, "Run"));
main.appendChild(table("run", ["scene", "mode", "isa", "lanes", "threads", "size", "samples"], [[
  cell("scene", stats.scene), cell("mode", stats.mode), cell("isa", stats.isa), cell("lanes", stats.lanes),
  cell("threads", stats.threads), el("td", {}, stats.width + " x " + stats.height), cell("samples", stats.samples)]]));
main.appendChild(table("totals", ["primary rays", "secondary rays", "shadow rays", "total rays", "Mrays/s"], [[
  cell("rays.primary", stats.rays.primary), cell("rays.secondary", stats.rays.secondary),
  cell("rays.shadow", stats.rays.shadow), cell("rays.total", stats.rays.total),
  cell("mrays_per_s", stats.mrays_per_s)]]));
main.appendChild(el("h2", {}, "Bounces"));
const depths = stats.bounces.map(b => String(b.depth));
const charts = el("div", {class: "charts"});
charts.appendChild(barChart("chart-rays", "rays per bounce (shadow rays included)", depths,
  stats.bounces.map(b => b.rays + b.shadow_rays), Math.max(0, ...stats.bounces.map(b => b.rays + b.shadow_rays)), ""));
charts.appendChild(barChart("chart-lanes", "lane utilisation per bounce", depths,
  stats.bounces.map(b => b.lane_utilization), 1, ""));
main.appendChild(charts);
main.appendChild(table("bounces", ["depth", "rays", "shadow rays", "lane utilisation"], stats.bounces.map((b, i) => [
  cell("bounces." + i + ".depth", b.depth), cell("bounces." + i + ".rays", b.rays),
  cell("bounces." + i + ".shadow_rays", b.shadow_rays),
  cell("bounces." + i + ".lane_utilization", b.lane_utilization)])));
main.appendChild(el("h2", {}, "Stage times (s)"));
const stageRows = [["load", "build", "render", "write"].map(k => cell("time_s." + k, stats.time_s[k]))];
main.appendChild(table("stages", ["load", "build", "render", "write"], stageRows));
if (stats.bounces.some(b => b.time_s)) {
  main.appendChild(table("bounce-stages", ["depth", "intersect", "shade", "shadow", "compact"],
    stats.bounces.map((b, i) => [cell("bounces." + i + ".depth", b.depth)].concat(
      ["intersect", "shade", "shadow", "compact"].map(k => cell("bounces." + i + ".time_s." + k, b.time_s[k]))))));
}
main.appendChild(el("h2", {}, "Machine"));
const m = stats.machine;
main.appendChild(table("machine", ["cpu", "isas", "compiler", "build type", "version", "commit"], [[
  cell("machine.cpu", m.cpu), cell("machine.isas", m.isas.join(" ")), cell("machine.compiler", m.compiler),
  cell("machine.build_type", m.build_type), cell("machine.version", m.version), cell("machine.commit", m.commit)]]));
document.body.setAttribute("data-ready", "1");
)JS";

constexpr const char* style = R"CSS(
body { font-family: sans-serif; margin: 1.5em; background: #fafafa; color: #222; }
figure { display: inline-block; margin: 0 1em 1em 0; vertical-align: top; }
figure img { image-rendering: pixelated; border: 1px solid #ccc; min-width: 320px; height: auto; }
figcaption { font-size: 90%; color: #555; }
table { border-collapse: collapse; margin: 0.5em 0 1em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: right; }
th { background: #eee; }
.charts svg { margin-right: 1em; background: #fff; border: 1px solid #ddd; font-size: 11px; }
.charts .title { font-weight: bold; }
)CSS";

}  // namespace

std::string base64(const std::vector<std::uint8_t>& bytes) {
    static constexpr char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
        const std::uint32_t n = std::uint32_t(bytes[i]) << 16 |
                                (i + 1 < bytes.size() ? std::uint32_t(bytes[i + 1]) << 8 : 0u) |
                                (i + 2 < bytes.size() ? std::uint32_t(bytes[i + 2]) : 0u);
        out += digits[(n >> 18) & 63];
        out += digits[(n >> 12) & 63];
        out += i + 1 < bytes.size() ? digits[(n >> 6) & 63] : '=';
        out += i + 2 < bytes.size() ? digits[n & 63] : '=';
    }
    return out;
}

std::string report_html(const std::string& title, const std::string& stats_json, const std::vector<ReportImage>& images) {
    std::string page = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>raylanes: " +
                       escape_html(title) + "</title>\n<style>" + style + "</style>\n</head>\n<body>\n<h1>raylanes: " +
                       escape_html(title) + "</h1>\n<div id=\"images\">\n";
    for (std::size_t i = 0; i < images.size(); ++i) {
        page += "<figure><img id=\"" + std::string(i == 0 ? "image" : "aov-" + std::to_string(i)) +
                "\" alt=\"" + escape_html(images[i].caption) + "\" src=\"data:image/png;base64," +
                base64(images[i].png) + "\"><figcaption>" + escape_html(images[i].caption) + "</figcaption></figure>\n";
    }
    page += "</div>\n<div id=\"main\"></div>\n<script type=\"application/json\" id=\"stats\">" +
            escape_script(stats_json) + "</script>\n<script>" + script + "</script>\n</body>\n</html>\n";
    return page;
}

void check_report_path(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext != ".html" && ext != ".htm") throw Error("--report: expected a file name ending in .html, got '" + path + "'");
    const std::string folder = folder_of(path);
    if (::access(folder.c_str(), W_OK | X_OK) != 0)
        throw Error(path + ": cannot write report: folder '" + folder + "' does not exist or is not writable");
}

void stage_report(const std::string& path, const std::string& title, const std::string& stats_json,
                  const Image& image, Tonemap tonemap, const std::vector<AovImage>& aovs, OutputSet& outputs) {
    std::vector<ReportImage> images;
    images.push_back({"image", encode_png(Rgb8Image{image.width, image.height, to_8bit(image, tonemap)})});
    for (const AovImage& aov : aovs)
        images.push_back({std::string("AOV ") + aov_caption(aov.kind), encode_png(false_colour(aov.values, aov_caption(aov.kind)))});
    for (const ReportImage& i : images)
        if (i.png.empty()) throw Error(path + ": cannot write: encoding failed", 1);
    const std::string page = report_html(title, stats_json, images);
    outputs.stage(path, page);
}

}  // namespace rt::app

// render --report: one self-contained HTML page of a run (image, AOVs, charts, stage times, machine).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "image/image.h"
#include "render/aov.h"

namespace rt::app {

/// A picture of the page: a caption and its PNG bytes (inlined as a data: URI).
struct ReportImage {
    std::string caption;
    std::vector<std::uint8_t> png;
};

/// Standard base64 (RFC 4648, with padding).
[[nodiscard]] std::string base64(const std::vector<std::uint8_t>& bytes);

/// The page: `stats_json` (the --stats document of the same run) is embedded as JSON, and the
/// page's script draws every table and chart from it (inline SVG), so the page shows exactly the
/// figures of the stats file; images[0] is the render, the rest AOVs. No network: all inline.
[[nodiscard]] std::string report_html(const std::string& title, const std::string& stats_json,
                                      const std::vector<ReportImage>& images);

/// Checks before rendering that `path` ends in .html or .htm and its folder is writable.
/// Throws rt::Error(2) otherwise.
void check_report_path(const std::string& path);

/// Stages the page of a finished render for `path` in `outputs` (image/atomic_file.h): the image
/// tonemapped as its PNG is, then each AOV as its false-colour PNG. Throws rt::Error(1) on failure.
void stage_report(const std::string& path, const std::string& title, const std::string& stats_json,
                  const Image& image, Tonemap tonemap, const std::vector<AovImage>& aovs, OutputSet& outputs);

}  // namespace rt::app

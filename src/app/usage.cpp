// The CLI's help texts and option lists (README.md, "The CLI").
#include "app/usage.h"

#include <algorithm>
#include <utility>

#include "scene/name_suggestions.h"

namespace rt::app {

namespace {

struct Option {
    const char* names;  ///< "-o, --output" or "--width"
    const char* value;  ///< "FILE", or "" for a switch
    const char* help;   ///< one or more lines, each under 66 characters
};

struct Command {
    const char* name;
    const char* synopsis;  ///< after "raylanes "
    const char* summary;
    std::vector<Option> options;
};

const Option max_input_option{"--max-input-size", "N[K|M|G]",
                              "largest scene, mesh or image file read (default 1G;\n"
                              "docs/security.md)"};
const Option help_option{"-h, --help", "", "this text"};

const std::vector<Command>& commands() {
    static const std::vector<Command> table = {
        {"render",
         "render SCENE.json [options]      (or: raylanes SCENE.json [options])",
         "Renders SCENE.json (format: docs/scene-format.md). Options override the scene file.",
         {{"-o, --output", "FILE",
           "the image: .png, .ppm (8-bit), .hdr or .exr (linear float).\n"
           "Default: the scene file's name with .png, in the current\n"
           "folder (scenes/a.json -> ./a.png; the built-in scene -> raylanes.png)"},
          {"--width", "W", "image width in pixels (1..65536)"},
          {"--height", "H", "image height in pixels (1..65536)"},
          {"--samples", "N", "samples per pixel (1..1048576; a perfect square for jittered)"},
          {"--sampler", "S", "center | jittered | random: where in the pixel samples go"},
          {"--crop", "X0,Y0,X1,Y1", "render and write only the window X0 <= x < X1, Y0 <= y < Y1\n"
                                    "(the same pixels as the full render)"},
          {"--max-depth", "D", "reflect/refract bounces after the primary hit (0..1000)"},
          {"--seed", "S", "seed of the sample positions (0..4294967295)"},
          {"--mode", "M", "scalar | packet | wavefront (default wavefront); every mode\n"
                          "writes the same image, byte for byte"},
          {"--isa", "I", "auto | scalar | sse4.2 | avx2 | avx512 (default auto: the\n"
                         "widest this CPU has)"},
          {"--threads", "T", "worker threads; 0 (the default) = all cores"},
          {"--stats", "FILE|-", "counts, times and lane use as JSON (docs/stats.md); - = stdout"},
          {"--progress", "P", "auto | always | never (default auto: a bar when stderr is a\n"
                              "terminal)"},
          {"-q, --quiet", "", "no summary line on stderr"},
          {"--summary", "", "a table on stderr: rays per bounce, lane use, time per stage,\n"
                            "Mrays/s"},
          {"--aov", "LIST", "lanes,nodes,tests,depth,rays: per-pixel pictures of the SIMD\n"
                            "work beside the image, OUT.aov-NAME.png (false colour, legend)\n"
                            "and OUT.aov-NAME.pfm (raw values); docs/vectorization.md 4b"},
          {"--report", "FILE.html", "one self-contained page: image, AOVs, charts, machine"},
          {"--max-rays-per-sample", "N", "refuse scenes whose worst-case ray tree per sample is\n"
                                         "larger (default 65536; docs/security.md)"},
          max_input_option,
          help_option}},
        {"info",
         "info SCENE.json [options]",
         "Prints what is in the scene: counts, bounds, materials, BVH statistics, the ISAs.",
         {max_input_option, help_option}},
        {"explain",
         "explain SCENE.json --pixel X,Y [--sample K] [--json] [options]",
         "Prints the ray tree of pixel (X, Y) (0,0 top-left) as the scalar renderer traces it:\n"
         "one line per ray and hit, indented by depth, with each light's Blinn-Phong terms and\n"
         "shadow ray, each dielectric's Fresnel split and Beer factor, what each node adds to the\n"
         "pixel, and the pixel's value: the average of all samples (the rendered pixel's 8-bit\n"
         "value) or, with --sample K, sample K's own.",
         {{"--pixel", "X,Y", "the pixel (required)"},
          {"--sample", "K", "only sample K (0..samples-1)"},
          {"--json", "", "the same tree as one JSON document"},
          {"--width", "W", "as for render"},
          {"--height", "H", "as for render"},
          {"--samples", "N", "as for render"},
          {"--max-depth", "D", "as for render"},
          {"--seed", "S", "as for render"},
          {"--sampler", "center|jittered|random", "as for render"},
          {"--max-rays-per-sample", "N", "as for render"},
          max_input_option,
          help_option}},
        {"diff",
         "diff A B [--max-diff K]",
         "Compares two images (.png, .ppm, .hdr): differing pixels, the largest channel\n"
         "difference (0..255 for 8-bit images) and the PSNR. Exit 1 when the largest\n"
         "difference is over K (default 0: any difference).",
         {{"--max-diff", "K", "the largest channel difference still accepted (>= 0)"},
          max_input_option,
          help_option}},
    };
    return table;
}

const Command* find_command(std::string_view name) {
    for (const Command& c : commands())
        if (name == c.name) return &c;
    return nullptr;
}

/// Every spelling of every option of `c` ("-o", "--output", ...).
std::vector<std::string> spellings(const Command& c) {
    std::vector<std::string> out;
    for (const Option& o : c.options) {
        std::string names = o.names;
        for (std::size_t at = 0; at < names.size();) {
            const std::size_t comma = names.find(", ", at);
            out.push_back(names.substr(at, comma == std::string::npos ? std::string::npos : comma - at));
            at = comma == std::string::npos ? names.size() : comma + 2;
        }
    }
    return out;
}

/// Names users bring from other renderers (pbrt, POV-Ray, Blender), and what raylanes calls them.
const std::vector<std::pair<std::string, std::string>>& aliases() {
    static const std::vector<std::pair<std::string, std::string>> table = {
        {"--spp", "--samples"},   {"--pixelsamples", "--samples"}, {"--depth", "--max-depth"},
        {"--maxdepth", "--max-depth"}, {"--nthreads", "--threads"}, {"-j", "--threads"},
        {"--out", "--output"},    {"--outfile", "--output"},       {"-w", "--width"},
        {"--verbose", "--stats"}, {"--isa=native", "--isa"},
    };
    return table;
}

}  // namespace

const std::vector<std::string>& command_names() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> out;
        for (const Command& c : commands()) out.emplace_back(c.name);
        return out;
    }();
    return names;
}

std::string command_usage(std::string_view command) {
    const Command* c = find_command(command);
    if (c == nullptr) {
        std::string text = "usage:\n";
        for (const Command& k : commands()) text += std::string("  raylanes ") + k.synopsis + "\n";
        text +=
            "  raylanes                        renders the built-in default scene to raylanes.png\n"
            "  raylanes --help | --version\n"
            "\n"
            "raylanes COMMAND --help tells more of each command. Exit codes: 0 done, 1 failure\n"
            "while rendering or writing, 2 bad usage or a bad scene.\n";
        return text;
    }
    std::string text = std::string("usage: raylanes ") + c->synopsis + "\n\n" + c->summary + "\n\noptions:\n";
    for (const Option& o : c->options) {
        std::string head = std::string("  ") + o.names + (*o.value ? std::string(" ") + o.value : "");
        std::string help = o.help;
        std::size_t at = 0;
        bool first = true;
        while (at <= help.size()) {
            const std::size_t nl = help.find('\n', at);
            const std::string line = help.substr(at, nl == std::string::npos ? std::string::npos : nl - at);
            std::string left = first ? head : "";
            if (left.size() < 26) left.resize(26, ' ');
            else if (first) left += "\n" + std::string(26, ' ');
            text += left + line + "\n";
            first = false;
            if (nl == std::string::npos) break;
            at = nl + 1;
        }
    }
    text += "\nExit codes: 0 done, 1 failure while rendering or writing, 2 bad usage or a bad scene.\n";
    return text;
}

Error unknown_option(std::string_view command, const std::string& option) {
    const std::string name(command);
    const Command* c = find_command(command);
    const std::string see = "(see raylanes " + name + " --help)";
    if (c == nullptr) return Error(name + ": unknown option '" + option + "' " + see);
    const std::vector<std::string> known = spellings(*c);
    std::string suggestion;
    for (const auto& [alias, real] : aliases())
        if (option == alias && std::find(known.begin(), known.end(), real) != known.end()) suggestion = real;
    if (suggestion.empty()) {
        // Compare long options without their dashes: "-samples" and "samples" are both near "--samples".
        const std::string bare = option.substr(std::min(option.find_first_not_of('-'), option.size()));
        std::vector<std::string> bare_known;
        for (const std::string& k : known) bare_known.push_back(k.substr(k.find_first_not_of('-')));
        const std::string near = nearest_name(bare, bare_known);
        for (std::size_t i = 0; i < known.size() && !near.empty(); ++i)
            if (bare_known[i] == near && known[i].size() > 2) {
                suggestion = known[i];
                break;
            }
    }
    const std::string shown = option.size() > 60 ? option.substr(0, 60) + "..." : option;
    return Error(name + ": unknown option '" + shown + "'" +
                 (suggestion.empty() ? " " : "; did you mean '" + suggestion + "'? ") + see);
}

long long parse_integer(const std::string& flag, const std::string& text, long long lo, long long hi) {
    std::size_t used = 0;
    long long v = 0;
    try {
        v = std::stoll(text, &used, 10);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used != text.size() || text.empty() || v < lo || v > hi)
        throw Error(flag + ": expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" +
                    text + "'");
    return v;
}

Error unknown_command(const std::string& command) {
    const std::string near = nearest_name(command, command_names());
    const std::string shown = command.size() > 60 ? command.substr(0, 60) + "..." : command;
    return Error("unknown command '" + shown + "'" + (near.empty() ? "" : "; did you mean '" + near + "'?") +
                 " (see raylanes --help)");
}

}  // namespace rt::app

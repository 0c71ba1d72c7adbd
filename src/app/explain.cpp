// `raylanes explain`: argument parsing, and the recorded ray tree (render/explain.h) printed as text or JSON.
#include "app/explain.h"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "app/overrides.h"
#include "app/usage.h"
#include "core/error.h"
#include "geometry/prim_id.h"
#include "render/explain.h"
#include "render/scene_data.h"
#include "scene/load.h"

namespace rt::app {
namespace {

struct ExplainArgs {
    std::string scene_path;
    std::optional<int> x, y, sample;
    SceneOverrides overrides;
    bool json = false, help = false;
};

ExplainArgs parse(const std::vector<std::string>& argv) {
    ExplainArgs e;
    for (std::size_t i = 0; i < argv.size(); ++i) {
        std::string a = argv[i];
        std::optional<std::string> inline_value;
        if (a.rfind("--", 0) == 0 && a.find('=') != std::string::npos) {
            inline_value = a.substr(a.find('=') + 1);
            a = a.substr(0, a.find('='));
        }
        const auto value = [&]() -> std::string {
            if (inline_value) return *inline_value;
            if (i + 1 >= argv.size()) throw Error(a + ": missing value");
            return argv[++i];
        };
        if (a == "--help" || a == "-h") {
            e.help = true;
        } else if (a == "--json") {
            e.json = true;
        } else if (a == "--pixel") {
            const std::string v = value();
            const std::size_t comma = v.find(',');
            if (comma == std::string::npos)
                throw Error("--pixel: expected X,Y (two integers, 0,0 top-left), got '" + v + "'");
            e.x = int(parse_integer("--pixel", v.substr(0, comma), 0, 65535));
            e.y = int(parse_integer("--pixel", v.substr(comma + 1), 0, 65535));
        } else if (a == "--sample") {
            e.sample = int(parse_integer(a, value(), 0, (1 << 20) - 1));
        } else if (parse_override(a, value, e.overrides)) {
            // the overrides render takes (app/overrides.h)
        } else if (!a.empty() && a[0] == '-') {
            throw unknown_option("explain", a);
        } else if (e.scene_path.empty()) {
            e.scene_path = a;
        } else {
            throw Error("explain: more than one scene file given ('" + e.scene_path + "', '" + a + "')");
        }
    }
    return e;
}


// ---- text ---------------------------------------------------------------------------------

std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}
/// "(x, y, z)" with %.6g numbers (one snprintf: no chain of string concatenations).
std::string triple(double x, double y, double z) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "(%.6g, %.6g, %.6g)", x, y, z);
    return buf;
}
std::string vec(const Float3& v) { return triple(v.x, v.y, v.z); }
std::string fixed_value(const std::array<std::int64_t, 3>& f) {
    return triple(double(f[0]) / 4294967296.0, double(f[1]) / 4294967296.0, double(f[2]) / 4294967296.0);
}
bool is_zero(const Float3& v) { return v.x == 0.f && v.y == 0.f && v.z == 0.f; }

const char* material_type(MaterialType t) {
    switch (t) {
        case MaterialType::phong: return "phong";
        case MaterialType::mirror: return "mirror";
        case MaterialType::dielectric: return "dielectric";
    }
    return "?";
}

std::string primitive(const Scene& scene, std::int32_t prim) {
    const PrimId p = PrimIds(scene.primitives(), scene.planes.size()).decode(prim);
    return std::string(p.kind_name()) + " " + std::to_string(p.index);
}

void print_node(const Scene& scene, const PixelTrace& tr, int index, std::ostream& out) {
    const RayNode& n = tr.nodes[std::size_t(index)];
    const std::string pad(std::size_t(2 + 4 * n.depth), ' ');
    out << pad << ray_kind_name(n.kind) << " ray (depth " << n.depth << "): origin " << vec(n.origin) << "  dir "
        << vec(n.dir) << "  weight " << vec(n.weight) << "  medium "
        << (is_zero(n.medium) ? std::string("vacuum") : "attenuation " + vec(n.medium)) << "\n";
    const std::string in = pad + "  ";
    if (!n.hit) {
        out << in << "miss: background";
        if (!is_zero(n.medium)) out << " (escaped inside a medium: Beer's factor 0 where a > 0)";
        out << "\n";
    } else {
        const Material& m = scene.materials.at(std::size_t(n.material));
        out << in << "hit t " << num(n.t) << "  " << primitive(scene, n.prim) << "  material \"" << m.name << "\" ("
            << material_type(m.type) << ")  point " << vec(n.point) << "  normal " << vec(n.normal) << "  "
            << (n.entering ? "entering" : "leaving") << "\n";
        if (!is_zero(n.medium))
            out << in << "Beer's factor exp(-a t) " << vec(n.beer) << "  weight at the hit " << vec(n.weight_at_hit)
                << "\n";
        for (const LightTerm& l : n.lights) {
            out << in << "light " << l.light << ": n.l " << num(l.n_dot_l) << "  diffuse kd*I*max(0,n.l) "
                << vec(l.diffuse) << "  n.h " << num(l.n_dot_h) << "  specular ks*I*max(0,n.h)^p " << vec(l.specular)
                << "  x weight = " << vec(l.contribution);
            if (!l.shadow_tested) {
                out << "  (shadows off)";
            } else if (l.blocked) {
                out << "  shadow ray blocked"
                    << (l.blocker >= 0 ? " by " + primitive(scene, l.blocker) : std::string()) << ": adds nothing";
            } else {
                out << "  shadow ray clear";
            }
            out << "\n";
        }
        if (n.dielectric) {
            const DielectricSplit& d = *n.dielectric;
            out << in << "dielectric ior " << num(d.ior) << ": eta " << num(d.eta) << "  ";
            if (d.total_internal_reflection) {
                out << "total internal reflection: R 1";  // no refracted ray, so no outside cosine
            } else {
                out << "cos " << num(d.cos_outside) << "  " << (d.schlick ? "Schlick R " : "constant R ") << num(d.r)
                    << "  (refract 1-R)";
            }
            out << "\n";
        }
    }
    for (const Deposit& d : n.deposits) {
        out << in << "+ " << term_name(d.term);
        if (d.term == Term::light) out << " " << d.light;
        out << " " << vec(d.color) << "\n";
    }
    out << in << "node adds " << fixed_value(n.adds) << " to the pixel\n";
    const auto spawn = [&](const char* what, const SpawnNote& s) {
        if (!s.exists || s.traced) return;
        out << in << what << " ray not traced: "
            << (n.depth >= scene.render.max_depth ? "max depth " + std::to_string(scene.render.max_depth) + " reached"
                                                  : "weight " + vec(s.weight) + " below min_weight " +
                                                        num(scene.render.min_weight))
            << "\n";
    };
    spawn("reflect", n.reflect);
    spawn("refract", n.refract);
    for (int c : n.children) print_node(scene, tr, c, out);
}

void print_text(const Scene& scene, const std::string& path, const PixelTrace& tr, std::ostream& out) {
    out << "pixel (" << tr.x << ", " << tr.y << ") of " << path << " (" << scene.camera.width << "x"
        << scene.camera.height << ", " << tr.samples << " samples, max depth " << scene.render.max_depth
        << "), traced by the scalar renderer\n";
    for (std::size_t i = 0; i < tr.roots.size(); ++i) {
        const RayNode& root = tr.nodes[std::size_t(tr.roots[i])];
        out << "sample " << root.sample << " of " << tr.samples << ", offset (" << num(tr.offsets[i][0]) << ", "
            << num(tr.offsets[i][1]) << ")\n";
        print_node(scene, tr, tr.roots[i], out);
    }
    const std::string tonemap = scene.render.tonemap == Tonemap::srgb ? "srgb" : "clamp";
    if (tr.only_sample) {
        out << "sample " << *tr.only_sample << " alone: " << vec(tr.linear) << " linear RGB, 8-bit ("
            << int(tr.rgb8[0]) << ", " << int(tr.rgb8[1]) << ", " << int(tr.rgb8[2]) << ") after tonemap " << tonemap
            << "\n";
        if (tr.samples > 1)
            out << "note: the rendered pixel is the average of all " << tr.samples
                << " samples; run without --sample for it\n";
    } else {
        out << "pixel: average of " << tr.samples << " samples " << vec(tr.linear) << " linear RGB, 8-bit ("
            << int(tr.rgb8[0]) << ", " << int(tr.rgb8[1]) << ", " << int(tr.rgb8[2]) << ") after tonemap " << tonemap
            << " (the rendered image's pixel)\n";
    }
}

// ---- JSON ---------------------------------------------------------------------------------

nlohmann::json jvec(const Float3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }
nlohmann::json jfixed(const std::array<std::int64_t, 3>& f) {
    const auto value = [](std::int64_t v) { return double(v) / 4294967296.0; };
    return nlohmann::json::array({value(f[0]), value(f[1]), value(f[2])});
}

nlohmann::json json_node(const Scene& scene, const PixelTrace& tr, int index) {
    const RayNode& n = tr.nodes[std::size_t(index)];
    nlohmann::json j = {{"kind", ray_kind_name(n.kind)}, {"depth", n.depth}, {"origin", jvec(n.origin)},
                        {"direction", jvec(n.dir)}, {"weight", jvec(n.weight)}, {"medium", jvec(n.medium)}};
    if (n.hit) {
        const Material& m = scene.materials.at(std::size_t(n.material));
        nlohmann::json h = {{"t", n.t},
                            {"primitive", {{"kind", n.on_sphere ? "sphere" : "triangle"}, {"index", n.index}}},
                            {"material", m.name},
                            {"material_type", material_type(m.type)},
                            {"point", jvec(n.point)},
                            {"normal", jvec(n.normal)},
                            {"entering", n.entering},
                            {"beer", jvec(n.beer)},
                            {"weight_at_hit", jvec(n.weight_at_hit)}};
        nlohmann::json lights = nlohmann::json::array();
        for (const LightTerm& l : n.lights) {
            nlohmann::json lj = {{"light", l.light},         {"to_light", jvec(l.to_light)},
                                 {"n_dot_l", l.n_dot_l},     {"n_dot_h", l.n_dot_h},
                                 {"diffuse", jvec(l.diffuse)}, {"specular", jvec(l.specular)},
                                 {"contribution", jvec(l.contribution)}, {"shadow_tested", l.shadow_tested},
                                 {"blocked", l.blocked}};
            lj["distance"] = std::isinf(l.distance) ? nlohmann::json(nullptr) : nlohmann::json(l.distance);
            if (l.blocker >= 0) {
                const PrimId p = PrimIds(scene.primitives(), scene.planes.size()).decode(l.blocker);
                lj["blocked_by"] = {{"kind", p.kind_name()}, {"index", p.index}};
            }
            lights.push_back(lj);
        }
        h["lights"] = lights;
        if (n.dielectric) {
            const DielectricSplit& d = *n.dielectric;
            const nlohmann::json cos =
                d.total_internal_reflection ? nlohmann::json(nullptr) : nlohmann::json(d.cos_outside);
            h["dielectric"] = {{"ior", d.ior}, {"eta", d.eta}, {"cos", cos},
                               {"fresnel", d.schlick ? "schlick" : "constant"}, {"R", d.r},
                               {"total_internal_reflection", d.total_internal_reflection}};
        }
        j["hit"] = h;
    } else {
        j["hit"] = nullptr;
    }
    nlohmann::json deps = nlohmann::json::array();
    for (const Deposit& d : n.deposits) {
        nlohmann::json dj = {{"term", term_name(d.term)}, {"color", jvec(d.color)}, {"fixed", d.fixed}};
        if (d.term == Term::light) dj["light"] = d.light;
        deps.push_back(dj);
    }
    j["deposits"] = deps;
    j["adds"] = jfixed(n.adds);
    j["adds_fixed"] = n.adds;
    const auto spawn = [](const SpawnNote& s) {
        return nlohmann::json{{"exists", s.exists}, {"traced", s.traced}, {"weight", jvec(s.weight)}};
    };
    j["reflect"] = spawn(n.reflect);
    j["refract"] = spawn(n.refract);
    nlohmann::json children = nlohmann::json::array();
    for (int c : n.children) children.push_back(json_node(scene, tr, c));
    j["children"] = children;
    return j;
}

nlohmann::json json_trace(const Scene& scene, const std::string& path, const PixelTrace& tr) {
    nlohmann::json samples = nlohmann::json::array();
    for (std::size_t i = 0; i < tr.roots.size(); ++i) {
        samples.push_back({{"sample", tr.nodes[std::size_t(tr.roots[i])].sample},
                           {"offset", {tr.offsets[i][0], tr.offsets[i][1]}},
                           {"ray", json_node(scene, tr, tr.roots[i])}});
    }
    nlohmann::json j = {{"scene", path},
                        {"pixel", {tr.x, tr.y}},
                        {"width", scene.camera.width},
                        {"height", scene.camera.height},
                        {"samples", tr.samples},
                        {"max_depth", scene.render.max_depth},
                        {"tonemap", scene.render.tonemap == Tonemap::srgb ? "srgb" : "clamp"},
                        {"trees", samples},
                        {"film_sum_fixed", tr.sum},
                        {"linear", jvec(tr.linear)},
                        {"rgb8", {int(tr.rgb8[0]), int(tr.rgb8[1]), int(tr.rgb8[2])}}};
    j["only_sample"] = tr.only_sample ? nlohmann::json(*tr.only_sample) : nlohmann::json(nullptr);
    return j;
}

}  // namespace

int cmd_explain(const std::vector<std::string>& args) {
    const ExplainArgs e = parse(args);
    if (e.help) {
        std::fputs(command_usage("explain").c_str(), stdout);
        return 0;
    }
    if (e.scene_path.empty()) throw Error("explain: missing SCENE.json (see raylanes explain --help)");
    if (!e.x) throw Error("explain: missing --pixel X,Y (see raylanes explain --help)");
    Scene scene = load_scene_file(e.scene_path);
    apply_overrides(e.overrides, scene);
    if (*e.x >= scene.camera.width || *e.y >= scene.camera.height)
        throw Error("--pixel " + std::to_string(*e.x) + "," + std::to_string(*e.y) + ": outside the " +
                    std::to_string(scene.camera.width) + "x" + std::to_string(scene.camera.height) + " image");
    if (e.sample && *e.sample >= scene.render.samples)
        throw Error("--sample " + std::to_string(*e.sample) + ": the scene has " +
                    std::to_string(scene.render.samples) + " samples per pixel (0.." +
                    std::to_string(scene.render.samples - 1) + ")");
    const SceneData data = make_scene_data(scene, int(std::max(1u, std::thread::hardware_concurrency())));
    const PixelTrace trace = explain_pixel(scene, data, *e.x, *e.y, e.sample);
    if (!trace.deposits_match_film) throw Error("explain: the recorded deposits do not add up to the film", 1);
    if (e.json) {
        std::cout << json_trace(scene, e.scene_path, trace).dump(1) << "\n";
    } else {
        print_text(scene, e.scene_path, trace, std::cout);
    }
    return 0;
}

}  // namespace rt::app

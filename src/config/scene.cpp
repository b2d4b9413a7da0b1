#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "lpm/config/json_reader.hpp"
#include "lpm/config/scene.hpp"
#include "lpm/core/error.hpp"

namespace lpm::config {

using nlohmann::json;

double Scene::thickness() const {
  double t = 0;
  for (const auto& p : plies) t += p.thickness;
  return t;
}

namespace {

const std::vector<std::string> kAxes{"x", "y", "z"};

int axis_index(const std::string& name) {
  for (int a = 0; a < 3; ++a)
    if (kAxes[a] == name) return a;
  return -1;
}

// The criterion is read by the failure layer when the model is built (failure/criterion.hpp).
CriterionBlock criterion_block(const JsonObject& f) {
  return {f.value(), f.path()};
}

MaterialSpec parse_material(const std::string& name, JsonObject m) {
  MaterialSpec spec;
  spec.name = name;
  if (m.has("E") || m.has("nu")) {
    spec.isotropic_input = true;
    for (const char* key : {"E1", "E2", "E3", "G12", "G13", "G23", "nu12", "nu13", "nu23"}) {
      if (m.has(key))
        m.fail_here(std::string("give either \"E\" and \"nu\" (isotropic) or the nine orthotropic "
                                "constants, not both (found \"") +
                    key + "\")");
    }
    const double E = m.positive("E");
    const double nu = m.number("nu");
    if (!(nu > -1.0 && nu < 0.5)) m.fail("nu", "a Poisson's ratio in (-1, 0.5)");
    spec.constants = material::EngineeringConstants::isotropic(E, nu);
  } else {
    auto& c = spec.constants;
    c.E1 = m.positive("E1");
    c.E2 = m.positive("E2");
    c.E3 = m.positive("E3");
    c.G12 = m.positive("G12");
    c.G13 = m.positive("G13");
    c.G23 = m.positive("G23");
    c.nu12 = m.number("nu12");
    c.nu13 = m.number("nu13");
    c.nu23 = m.number("nu23");
  }
  spec.closure = m.choice("closure", {"tensor", "cyclic"}, "tensor") == "cyclic"
                     ? material::Closure::cyclic
                     : material::Closure::tensor;
  if (m.has("failure")) spec.failure = criterion_block(m.object("failure"));
  m.finish();
  return spec;
}

RegionSpec parse_region(JsonObject r) {
  RegionSpec region;
  // Unknown keys first: a misspelt "face" or "box" must be reported as such.
  for (const char* known : {"face", "box", "layers"})
    if (r.has(known)) r.raw(known);  // marks it as used, so finish() names only the unknown keys
  r.finish();
  if (r.has("face") == r.has("box"))
    r.fail_here("a region needs exactly one of \"face\" or \"box\"");
  if (r.has("face")) {
    region.kind = RegionSpec::Kind::face;
    const std::string face = r.choice("face", {"x-", "x+", "y-", "y+", "z-", "z+"}, "");
    region.axis = axis_index(face.substr(0, 1));
    region.side = face[1] == '+' ? 1 : 0;
    region.layers = static_cast<int>(r.integer("layers", 1, 1, 1000000));
  } else {
    region.kind = RegionSpec::Kind::box;
    const json& b = r.raw("box");
    const std::string expected = "two corner points [[x0,y0,z0],[x1,y1,z1]]";
    if (!b.is_array() || b.size() != 2) r.fail("box", expected);
    for (int c = 0; c < 2; ++c) {
      if (!b[c].is_array() || b[c].size() != 3) r.fail("box", expected);
      for (int a = 0; a < 3; ++a) {
        if (!b[c][a].is_number()) r.fail("box", expected);
        (c == 0 ? region.lo : region.hi)[a] = b[c][a].get<double>();
      }
    }
    for (int a = 0; a < 3; ++a) {
      if (region.lo[a] > region.hi[a])
        r.fail("box", "a first corner below the second in every coordinate (" + expected + ")");
    }
  }
  r.finish();
  return region;
}

GroupSpec parse_group(JsonObject g) {
  GroupSpec group;
  group.name = g.string("name");
  if (group.name.empty() || group.name.find_first_of(", \"\n\t") != std::string::npos)
    g.fail("name",
           "a non-empty name without spaces, commas or quotes (it becomes CSV column names)");
  group.region = parse_region(g.object("region"));
  auto claim = [&](int axis, Prescription p, double value, const JsonObject& where,
                   const std::string& key) {
    if (group.prescription[axis] != Prescription::none)
      where.fail(key, "each component prescribed once per group (component " + kAxes[axis] +
                          " is given twice)");
    group.prescription[axis] = p;
    group.value[axis] = value;
  };
  if (g.has("fix")) {
    const json& fix = g.raw("fix");
    if (!fix.is_array() || fix.empty())
      g.fail("fix", "a non-empty array of components such as [\"x\", \"y\", \"z\"]");
    for (std::size_t i = 0; i < fix.size(); ++i) {
      const int a = fix[i].is_string() ? axis_index(fix[i].get<std::string>()) : -1;
      if (a < 0)
        throw InputError(g.file() + ": " + g.child_path("fix") + "[" + std::to_string(i) +
                         "]: expected one of \"x\", \"y\", \"z\", got " + describe(fix[i]));
      claim(a, Prescription::displacement, 0.0, g, "fix");
    }
  }
  for (const auto& [key, kind] :
       {std::pair{std::string("displacement"), Prescription::displacement},
        std::pair{std::string("force"), Prescription::force},
        std::pair{std::string("traction"), Prescription::force}}) {
    if (!g.has(key)) continue;
    JsonObject values = g.object(key);
    for (int a = 0; a < 3; ++a) {
      if (!values.has(kAxes[a])) continue;
      claim(a, kind, values.number(kAxes[a]), values, kAxes[a]);
      group.traction[a] = key == "traction";
    }
    values.finish();
    if (values.value().empty()) g.fail(key, "an object with at least one of \"x\", \"y\", \"z\"");
  }
  if (g.has("distribution")) {
    if (std::none_of(group.prescription.begin(), group.prescription.end(),
                     [](Prescription p) { return p == Prescription::force; }))
      g.fail_here(
          "\"distribution\" shapes a \"force\" or \"traction\", but this group prescribes neither");
    JsonObject d = g.object("distribution");
    auto& dist = group.distribution;
    const std::string profile =
        d.choice("profile", {"uniform", "sinusoidal_x", "sinusoidal_y", "bisinusoidal"}, "");
    if (profile.empty())
      d.fail("profile", "one of \"uniform\", \"sinusoidal_x\", \"sinusoidal_y\", \"bisinusoidal\"");
    auto positive_span = [&](std::size_t count) {
      const std::string expected =
          count == 1 ? "an array of 1 positive number (the half-wavelength)"
                     : "an array of 2 positive numbers [a, b] (the half-wavelengths along x and y)";
      if (!d.has("span")) d.fail("span", expected);
      const json& v = d.raw("span");
      if (!v.is_array() || v.size() != count) d.fail("span", expected);
      std::vector<double> out;
      for (const auto& e : v) {
        if (!e.is_number() || !std::isfinite(e.get<double>()) || !(e.get<double>() > 0))
          d.fail("span", expected);
        out.push_back(e.get<double>());
      }
      return out;
    };
    if (profile == "uniform") {
      dist.profile = LoadDistribution::Profile::uniform;
      for (const char* key : {"span", "origin"})
        if (d.has(key)) d.fail_here(std::string("the uniform profile takes no \"") + key + "\"");
    } else {
      if (profile == "sinusoidal_x") {
        dist.profile = LoadDistribution::Profile::sinusoidal_x;
        dist.span[0] = positive_span(1)[0];
      } else if (profile == "sinusoidal_y") {
        dist.profile = LoadDistribution::Profile::sinusoidal_y;
        dist.span[1] = positive_span(1)[0];
      } else {
        dist.profile = LoadDistribution::Profile::bisinusoidal;
        const auto span = positive_span(2);
        dist.span = {span[0], span[1]};
      }
      if (d.has("origin")) {
        const auto origin = d.numbers("origin", 2);
        dist.origin = {origin[0], origin[1]};
      }
    }
    d.finish();
  }
  g.finish();
  return group;
}

ProfileSpec parse_profile(JsonObject p) {
  ProfileSpec spec;
  spec.name = p.string("name");
  const bool plain =
      !spec.name.empty() && spec.name.size() <= 100 && spec.name.front() != '.' &&
      std::all_of(spec.name.begin(), spec.name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
      });
  if (!plain)
    p.fail("name",
           "a file name of letters, digits, '_', '-' and '.' (not starting with '.'); it becomes "
           "profiles/<name>.csv");
  for (const char* known : {"line", "plane"})
    if (p.has(known)) p.raw(known);
  p.finish();
  if (p.has("line") == p.has("plane"))
    p.fail_here("a profile needs exactly one of \"line\" or \"plane\"");
  if (p.has("line")) {
    spec.kind = ProfileSpec::Kind::line;
    JsonObject l = p.object("line");
    const std::string axis = l.choice("axis", kAxes, "");
    if (axis.empty()) l.fail("axis", "one of \"x\", \"y\", \"z\" (the direction of the line)");
    spec.axis = axis_index(axis);
    static constexpr const char* other[] = {"[y, z]", "[x, z]", "[x, y]"};
    if (!l.has("at"))
      l.fail("at", std::string("the line's other two coordinates ") + other[spec.axis]);
    const json& at = l.raw("at");
    if (!at.is_array() || at.size() != 2 || !at[0].is_number() || !at[1].is_number() ||
        !std::isfinite(at[0].get<double>()) || !std::isfinite(at[1].get<double>()))
      l.fail("at", std::string("an array of 2 numbers, the line's other two coordinates ") +
                       other[spec.axis]);
    spec.at = {at[0].get<double>(), at[1].get<double>()};
    l.finish();
  } else {
    spec.kind = ProfileSpec::Kind::plane;
    JsonObject l = p.object("plane");
    const std::string axis = l.choice("normal", kAxes, "");
    if (axis.empty()) l.fail("normal", "one of \"x\", \"y\", \"z\" (the normal of the plane)");
    spec.axis = axis_index(axis);
    spec.at[0] = l.number("at");
    l.finish();
  }
  return spec;
}

// Line and column (1-based; a column counts characters, not bytes) of byte `offset` in `text`.
std::pair<std::size_t, std::size_t> line_column(const std::string& text, std::size_t offset) {
  std::size_t line = 1, column = 1;
  offset = std::min(offset, text.size());
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else if ((static_cast<unsigned char>(text[i]) & 0xC0) !=
               0x80) {  // not a UTF-8 continuation byte
      ++column;
    }
  }
  return {line, column};
}

// Builds the document from SAX events, like nlohmann's own DOM parser, and in addition refuses
// duplicate keys (JSON keeps only one of them: a silently ignored value) and absurd nesting (no
// config needs it; recursive code such as dump() would overflow the stack on it).
class StrictDomBuilder : public nlohmann::json_sax<json> {
 public:
  static constexpr std::size_t kMaxDepth = 100;

  explicit StrictDomBuilder(json& root) : root_(root) {}

  bool null() override { return put(nullptr); }
  bool boolean(bool v) override { return put(v); }
  bool number_integer(number_integer_t v) override { return put(v); }
  bool number_unsigned(number_unsigned_t v) override { return put(v); }
  bool number_float(number_float_t v, const string_t&) override { return put(v); }
  bool string(string_t& v) override { return put(v); }
  bool binary(binary_t& v) override { return put(json::binary(v)); }
  bool start_object(std::size_t) override { return open(json::object()); }
  bool start_array(std::size_t) override { return open(json::array()); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }
  bool key(string_t& k) override {
    if (stack_.back().value->contains(k)) {
      error_ = path_to(k) +
               ": the key appears twice in the same object (only one value would be used; "
               "remove the other)";
      return false;
    }
    key_ = k;
    return true;
  }
  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::detail::exception& e) override {
    error_position_ = position;
    std::string what = e.what();
    // Drop nlohmann's "[json.exception...] " tag and its own "parse error at line L, column C: ".
    if (auto p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
    if (what.rfind("parse error", 0) == 0) {
      if (auto p = what.find(": "); p != std::string::npos) what = what.substr(p + 2);
    }
    error_ = what;
    return false;
  }

  const std::string& error() const { return error_; }
  std::optional<std::size_t> error_position() const { return error_position_; }

 private:
  struct Level {
    json* value;
    std::string segment;  // how the parent names it: ".key" or "[i]"
  };

  std::string segment_for(const std::string& k) const {
    const bool plain = !k.empty() && k.find_first_of(". []\"") == std::string::npos;
    return plain ? k : "\"" + k + "\"";
  }
  std::string path_to(const std::string& k) const {
    std::string path;
    for (const auto& level : stack_) path += level.segment;
    const std::string last = segment_for(k);
    return path.empty() ? last : path + "." + last;
  }

  template <class Value>
  json* insert(Value&& v, std::string& segment) {
    if (stack_.empty()) {
      root_ = json(std::forward<Value>(v));
      return &root_;
    }
    json& parent = *stack_.back().value;
    if (parent.is_array()) {
      segment = "[" + std::to_string(parent.size()) + "]";
      parent.push_back(json(std::forward<Value>(v)));
      return &parent.back();
    }
    segment = (stack_.size() > 1 ? "." : "") + segment_for(key_);
    json& slot = parent[key_];
    slot = json(std::forward<Value>(v));
    return &slot;
  }
  template <class Value>
  bool put(Value&& v) {
    std::string segment;
    insert(std::forward<Value>(v), segment);
    return true;
  }
  bool open(json&& container) {
    if (stack_.size() >= kMaxDepth) {
      error_ = "nesting deeper than " + std::to_string(kMaxDepth) + " levels of objects and arrays";
      return false;
    }
    std::string segment;
    json* p = insert(std::move(container), segment);
    stack_.push_back({p, stack_.empty() ? std::string() : segment});
    return true;
  }
  bool close() {
    stack_.pop_back();
    return true;
  }

  json& root_;
  std::vector<Level> stack_;
  std::string key_;
  std::string error_;
  std::optional<std::size_t> error_position_;
};

// Where a parse error points: nlohmann reports the last character it read, which for an
// unexpected multi-character token (a string, number or literal) is that token's last character;
// point at its first character instead, like compilers do.
std::size_t error_offset(const std::string& text, std::size_t last_read,
                         const std::string& message) {
  if (last_read >= text.size()) return last_read;
  std::string token;  // what nlohmann found unexpected ("string literal", "','", ...)
  if (auto p = message.find("unexpected "); p != std::string::npos) {
    token = message.substr(p + 11, message.find(';', p) == std::string::npos
                                       ? std::string::npos
                                       : message.find(';', p) - p - 11);
  } else if (message.rfind("number overflow", 0) == 0) {
    token = "number literal";
  }
  if (token == "string literal" && text[last_read] == '"') {
    for (std::size_t j = last_read; j-- > 0;) {
      if (text[j] != '"') continue;
      std::size_t backslashes = 0;
      while (backslashes < j && text[j - 1 - backslashes] == '\\') ++backslashes;
      if (backslashes % 2 == 0) return j;
    }
    return last_read;
  }
  if (token.empty() && message.find("invalid literal") != std::string::npos) token = "literal";
  if (token == "number literal" || token == "true literal" || token == "false literal" ||
      token == "null literal" || token == "literal") {
    std::size_t j = last_read;
    while (j > 0 && (std::isalnum(static_cast<unsigned char>(text[j - 1])) || text[j - 1] == '.' ||
                     text[j - 1] == '+' || text[j - 1] == '-'))
      --j;
    return j;
  }
  return last_read;
}

json parse_json(const std::string& text, const std::string& file) {
  json root;
  StrictDomBuilder builder(root);
  const bool ok = json::sax_parse(text, &builder, json::input_format_t::json, /*strict=*/true,
                                  /*ignore_comments=*/true);
  if (ok) return root;
  if (auto position = builder.error_position()) {
    // `position` counts the characters read, the offending one included.
    const std::size_t offset =
        error_offset(text, *position > 0 ? *position - 1 : 0, builder.error());
    const auto [line, column] = line_column(text, offset);
    throw InputError(file + ":" + std::to_string(line) + ":" + std::to_string(column) +
                     ": malformed JSON: " + builder.error());
  }
  throw InputError(file + ": " + builder.error());
}

// lattice.surface_correction: a rule by name, or the booleans of the first version (true =
// "twin", the only rule it had; false = "off").
FaceRule face_rule(JsonObject& lattice) {
  const auto& value = lattice.raw("surface_correction");
  const char* expected = R"(one of "off", "twin", "mirror" (or true = "twin", false = "off"))";
  if (value.is_boolean()) return value.get<bool>() ? FaceRule::twin : FaceRule::off;
  if (!value.is_string()) lattice.fail("surface_correction", expected);
  const auto name = value.get<std::string>();
  for (const FaceRule rule : {FaceRule::off, FaceRule::twin, FaceRule::mirror})
    if (name == face_rule_name(rule)) return rule;
  lattice.fail("surface_correction", expected);
}

}  // namespace

const char* face_rule_name(FaceRule rule) {
  switch (rule) {
    case FaceRule::off:
      return "off";
    case FaceRule::twin:
      return "twin";
    case FaceRule::mirror:
      return "mirror";
  }
  return "off";
}

Scene parse_scene(const std::string& text, const std::filesystem::path& source_name) {
  const std::string file = source_name.string();
  const json root = parse_json(text, file);

  Scene scene;
  scene.source = source_name;
  JsonObject top(root, "", file);
  scene.title = top.string("title", source_name.stem().string());
  scene.units = top.choice("units", {"SI", "mm-N-MPa"}, "SI") == "SI" ? Units::SI : Units::mm_N_MPa;

  {
    JsonObject lattice = top.object("lattice");
    scene.radius = lattice.positive("radius");
    if (lattice.has("surface_correction")) scene.surface_correction = face_rule(lattice);
    scene.contact = lattice.boolean("contact", false);
    if (lattice.has("contact_penalty")) scene.contact_penalty = lattice.positive("contact_penalty");
    lattice.finish();
  }

  {
    JsonObject materials = top.object("materials");
    if (materials.value().empty()) materials.fail_here("expected at least one material");
    for (auto it = materials.value().begin(); it != materials.value().end(); ++it) {
      scene.materials.push_back(parse_material(it.key(), materials.object(it.key())));
    }
    materials.finish();
  }

  {
    JsonObject laminate = top.object("laminate");
    if (!laminate.has("plies")) laminate.fail("plies", "a non-empty array of plies");
    const json& plies = laminate.raw("plies");
    if (!plies.is_array() || plies.empty()) laminate.fail("plies", "a non-empty array of plies");
    for (std::size_t i = 0; i < plies.size(); ++i) {
      JsonObject p(plies[i], laminate.child_path("plies") + "[" + std::to_string(i) + "]", file);
      PlySpec ply;
      const std::string name = p.string("material");
      ply.material = -1;
      for (std::size_t m = 0; m < scene.materials.size(); ++m)
        if (scene.materials[m].name == name) ply.material = static_cast<int>(m);
      if (ply.material < 0) {
        std::string known;
        for (const auto& m : scene.materials)
          known += (known.empty() ? "\"" : ", \"") + m.name + "\"";
        p.fail("material", "the name of a material defined in \"materials\" (" + known + ")");
      }
      ply.angle = p.number("angle", 0.0);
      ply.thickness = p.positive("thickness");
      p.finish();
      scene.plies.push_back(ply);
    }
    if (laminate.has("interface")) {
      JsonObject itf = laminate.object("interface");
      if (itf.has("failure")) scene.interface_failure = criterion_block(itf.object("failure"));
      itf.finish();
    }
    laminate.finish();
  }

  {
    JsonObject specimen = top.object("specimen");
    scene.length = specimen.positive("length");
    scene.width = specimen.positive("width");
    if (specimen.has("cutouts")) {
      const json& cutouts = specimen.raw("cutouts");
      if (!cutouts.is_array()) specimen.fail("cutouts", "an array of cut-outs");
      for (std::size_t i = 0; i < cutouts.size(); ++i) {
        JsonObject c(cutouts[i], specimen.child_path("cutouts") + "[" + std::to_string(i) + "]",
                     file);
        CutoutSpec cut;
        const std::string type = c.choice("type", {"hole", "notch", "delamination"}, "");
        if (type.empty()) c.fail("type", "\"hole\", \"notch\" or \"delamination\"");
        if (type == "hole") {
          cut.kind = CutoutSpec::Kind::hole;
          auto center = c.numbers("center", 2);
          cut.center = {center[0], center[1]};
          cut.radius = c.positive("radius");
        } else if (type == "notch") {
          cut.kind = CutoutSpec::Kind::notch;
          auto from = c.numbers("from", 2), to = c.numbers("to", 2);
          cut.from = {from[0], from[1]};
          cut.to = {to[0], to[1]};
          if (cut.from == cut.to) c.fail("to", "an end point different from \"from\"");
          if (c.has("z")) {
            auto z = c.numbers("z", 2);
            if (!(z[1] > z[0]))
              c.fail("z", "[z0, z1] with z0 < z1 (the through-thickness range of the notch)");
            cut.z_limited = true;
            cut.z_range = {z[0], z[1]};
          }
        } else {
          cut.kind = CutoutSpec::Kind::delamination;
          cut.z = c.positive("z");
          auto from = c.numbers("from", 2), to = c.numbers("to", 2);
          cut.from = {std::min(from[0], to[0]), std::min(from[1], to[1])};
          cut.to = {std::max(from[0], to[0]), std::max(from[1], to[1])};
          if (!(cut.to[0] > cut.from[0]) || !(cut.to[1] > cut.from[1]))
            c.fail("to",
                   "the opposite corner of a rectangle of non-zero area (x and y both different "
                   "from \"from\")");
        }
        c.finish();
        scene.cutouts.push_back(cut);
      }
    }
    specimen.finish();
  }

  {
    if (!top.has("boundary")) top.fail("boundary", "a non-empty array of boundary groups");
    const json& boundary = top.raw("boundary");
    if (!boundary.is_array() || boundary.empty())
      top.fail("boundary", "a non-empty array of boundary groups");
    for (std::size_t i = 0; i < boundary.size(); ++i) {
      JsonObject g(boundary[i], "boundary[" + std::to_string(i) + "]", file);
      scene.groups.push_back(parse_group(g));
      for (std::size_t k = 0; k + 1 < scene.groups.size(); ++k) {
        if (scene.groups[k].name == scene.groups.back().name)
          g.fail("name", "a name not used by another group (\"" + scene.groups.back().name +
                             "\" is boundary[" + std::to_string(k) + "] already)");
      }
    }
  }

  if (top.has("loading")) {
    JsonObject loading = top.object("loading");
    scene.increments = static_cast<int>(loading.integer("increments", 1, 1, 100000000));
    loading.finish();
  }

  if (top.has("solver")) {
    JsonObject solver = top.object("solver");
    // The names come from one table (config/solver_method.hpp); choice() refuses any other.
    scene.solver.method = *solver_method_from_name(solver.choice(
        "method", solver_method_names(), solver_method_name(SolverMethod::automatic)));
    scene.solver.factor_stencil =
        solver.choice("factor_stencil", {"local", "tangent"}, "local") == "local"
            ? FactorStencil::local
            : FactorStencil::tangent;
    scene.solver.tolerance = solver.positive("tolerance", scene.solver.tolerance);
    if (scene.solver.tolerance >= 1.0)
      solver.fail("tolerance", "a relative tolerance below 1 (e.g. 1e-6)");
    if (solver.has("cascade_tolerance")) {
      scene.solver.cascade_tolerance = solver.positive("cascade_tolerance", 0.0);
      if (scene.solver.cascade_tolerance >= 1.0 ||
          scene.solver.cascade_tolerance < scene.solver.tolerance)
        solver.fail("cascade_tolerance",
                    "a relative tolerance in [solver.tolerance, 1) (e.g. 1e-4)");
    } else {
      scene.solver.cascade_tolerance = default_cascade_tolerance(scene.solver.tolerance);
    }
    scene.solver.max_iterations =
        solver.integer("max_iterations", scene.solver.max_iterations, 1, std::int64_t{1} << 50);
    if (solver.has("local")) {
      JsonObject local = solver.object("local");
      auto& spec = scene.solver.local;
      spec.given = true;
      spec.enabled = local.boolean("enabled", true);
      spec.hops = static_cast<int>(local.integer("hops", spec.hops, 1, 1000));
      spec.growths = static_cast<int>(local.integer("growths", spec.growths, 0, 20));
      spec.max_fraction = local.positive("max_fraction", spec.max_fraction);
      if (spec.max_fraction > 1.0) local.fail("max_fraction", "a share of the particles in (0, 1]");
      spec.reduction = local.positive("reduction", spec.reduction);
      if (spec.reduction >= 1.0) local.fail("reduction", "a factor below 1 (e.g. 0.05)");
      local.finish();
    }
    solver.finish();
  }

  if (top.has("failure")) {
    JsonObject f = top.object("failure");
    auto& fc = scene.failure;
    fc.enabled = f.boolean("enabled", true);
    fc.batch_fraction = f.positive("batch_fraction", fc.batch_fraction);
    if (fc.batch_fraction > 1.0) f.fail("batch_fraction", "a fraction in (0, 1]");
    fc.max_rebalances =
        static_cast<int>(f.integer("max_rebalances", fc.max_rebalances, 1, 100000000));
    fc.overshoot = f.positive("overshoot", fc.overshoot);
    fc.cleave = f.boolean("cleave", fc.cleave);
    fc.remove_mechanisms = f.boolean("remove_mechanisms", fc.remove_mechanisms);
    fc.min_increment_fraction = f.positive("min_increment_fraction", fc.min_increment_fraction);
    if (fc.min_increment_fraction > 1.0) f.fail("min_increment_fraction", "a fraction in (0, 1]");
    fc.stop_at_load_fraction = f.non_negative("stop_at_load_fraction", fc.stop_at_load_fraction);
    if (fc.stop_at_load_fraction >= 1.0) f.fail("stop_at_load_fraction", "a fraction in [0, 1)");
    fc.scatter = f.non_negative("scatter", fc.scatter);
    if (fc.scatter >= 0.5) f.fail("scatter", "a coefficient of variation in [0, 0.5)");
    fc.seed = static_cast<std::uint64_t>(f.integer("seed", 1, 0, std::int64_t{1} << 62));
    if (f.has("no_fail")) {
      const json& zones = f.raw("no_fail");
      if (!zones.is_array())
        f.fail("no_fail", "an array of regions ({\"face\": ...} or {\"box\": ...})");
      for (std::size_t i = 0; i < zones.size(); ++i)
        fc.no_fail.push_back(parse_region(JsonObject(
            zones[i], f.child_path("no_fail") + "[" + std::to_string(i) + "]", f.file())));
    }
    f.finish();
  }

  scene.output.directory = std::filesystem::path("out") / source_name.stem();
  if (top.has("output")) {
    JsonObject o = top.object("output");
    if (o.has("directory")) {
      const std::string dir = o.string("directory");
      if (dir.empty()) o.fail("directory", "a non-empty directory path");
      scene.output.directory = dir;
    }
    scene.output.vtk_every =
        static_cast<int>(o.integer("vtk_every", scene.output.vtk_every, 0, 100000000));
    scene.output.checkpoint_every = static_cast<int>(
        o.integer("checkpoint_every", scene.output.checkpoint_every, 0, 100000000));
    if (o.has("fields")) {
      const json& fields = o.raw("fields");
      const std::vector<std::string> known{"displacement", "damage", "damage_by_family", "ply",
                                           "stress"};
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "\"" : ", \"") + k + "\"";
      if (!fields.is_array()) o.fail("fields", "an array of field names (" + list + ")");
      scene.output.fields.clear();
      for (std::size_t i = 0; i < fields.size(); ++i) {
        const json& f = fields[i];
        if (!f.is_string() ||
            std::find(known.begin(), known.end(), f.get<std::string>()) == known.end())
          throw InputError(file + ": " + o.child_path("fields") + "[" + std::to_string(i) +
                           "]: expected one of " + list + ", got " + describe(f));
        scene.output.fields.push_back(f.get<std::string>());
      }
    }
    scene.output.broken_bond_lines = o.boolean("broken_bonds", false);
    if (o.has("profiles")) {
      const json& profiles = o.raw("profiles");
      if (!profiles.is_array())
        o.fail("profiles", "an array of profiles ({\"name\": ..., \"line\" or \"plane\": ...})");
      const double extent[3] = {scene.length, scene.width, scene.thickness()};
      for (std::size_t i = 0; i < profiles.size(); ++i) {
        JsonObject p(profiles[i], o.child_path("profiles") + "[" + std::to_string(i) + "]", file);
        auto spec = parse_profile(p);
        for (std::size_t k = 0; k < scene.output.profiles.size(); ++k)
          if (scene.output.profiles[k].name == spec.name)
            p.fail("name", "a name not used by another profile (\"" + spec.name + "\" is " +
                               o.child_path("profiles") + "[" + std::to_string(k) + "] already)");
        // The coordinates must lie on the specimen [0, length] x [0, width] x [0, thickness].
        const int axes[2][2] = {{spec.axis == 0 ? 1 : 0, spec.axis == 2 ? 1 : 2}, {spec.axis, -1}};
        const int* check = axes[spec.kind == ProfileSpec::Kind::line ? 0 : 1];
        for (int c = 0; c < 2 && check[c] >= 0; ++c) {
          const double v = spec.at[c], e = extent[check[c]];
          if (v < -1e-9 * e || v > e * (1 + 1e-9)) {
            std::ostringstream msg;
            msg << file << ": "
                << p.child_path(spec.kind == ProfileSpec::Kind::line ? "line" : "plane")
                << ".at: " << kAxes[check[c]] << " = " << v << " lies outside the specimen, whose "
                << kAxes[check[c]] << " runs over [0, " << e << "]";
            throw InputError(msg.str());
          }
        }
        scene.output.profiles.push_back(spec);
      }
    }
    o.finish();
  }
  top.finish();
  return scene;
}

Scene load_scene(const std::filesystem::path& config_path) {
  if (std::filesystem::is_directory(config_path))
    throw InputError(config_path.string() + ": is a directory, not a config file");
  std::ifstream in(config_path, std::ios::binary);
  if (!in) {
    throw InputError(config_path.string() + ": cannot open the config file (" +
                     (std::filesystem::exists(config_path) ? "not readable" : "no such file") +
                     ")");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scene(text.str(), config_path);
}

}  // namespace lpm::config

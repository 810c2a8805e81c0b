#include "granular_hopper/rom/terrain_config.h"

#include <algorithm>
#include <cmath>

#include "granular_hopper/core/kickoff_profile.h"

namespace granular_hopper::rom {

using core::ConfigError;
using core::Interval;
using core::UnderKey;
using core::YamlReader;

namespace {

// Upper ends of the ranges: far beyond any regolith a plate or a foot meets, yet finite, so that a typo of a few
// orders of magnitude is refused rather than simulated.
constexpr double kMaxStiffness = 1e9;            // N/m
constexpr double kMaxUnloadingStiffness = 1e12;  // N/m
constexpr double kMaxDamping = 1e7;              // N s/m
constexpr double kMaxDrag = 1e7;                 // N s^2/m^2
constexpr double kMaxDepthGain = 1e9;            // N s^2/m^3
constexpr double kMaxMassPerDepth = 1e5;         // kg/m
constexpr double kMaxMu = 2.0;
constexpr double kMaxExponent = 10.0;  // of the power-law friction: cos(theta)^10 is already a spike at 0 deg

void ReadFriction(YamlReader& s, RomTerrainConfig& c) {
  c.friction.mode = s.String("mode", c.friction.mode, {"fixed", "table", "power"});
  if (s.Has("table")) {
    YamlReader t = s.Child("table");
    c.friction.table_angle_deg = t.NumberList("angle_deg", Interval::Any(), "deg");
    c.friction.table_mu = t.NumberList("mu", Interval::Any(), "");
    t.RejectUnknownKeys();
  } else {
    s.Child("table");  // an absent table keeps the paper's values
  }
}

void WriteFriction(const RomTerrainConfig& c, YAML::Node& s) {
  s["mode"] = c.friction.mode;
  s["table"]["angle_deg"] = core::YamlNumberList(c.friction.table_angle_deg);
  s["table"]["mu"] = core::YamlNumberList(c.friction.table_mu);
}

std::vector<RomLawSpec> BuildTable() {
  using S = SegmentShare;
  std::vector<RomLawSpec> t;
  t.push_back({"spring",
               "depth_dependent_resistance",
               "quasi-static bearing resistance growing with depth (hydrostatic-like)",
               "F_n = k z on virgin loading",
               "",
               true,
               [](RomTerrainConfig& c) -> bool& { return c.spring.enabled; },
               {{"stiffness", "N/m", Interval::OpenClosed(0.0, kMaxStiffness), 100.0, true, S::kDivided,
                 [](RomTerrainConfig& c) -> double& { return c.spring.stiffness_N_per_m; }}},
               [](const RomTerrainConfig& c, bool add, RomTerrainLaws& laws) {
                 DepthSpring law(c.spring.stiffness_N_per_m);
                 if (add) laws.spring = law;
               }});
  t.push_back({"plasticity",
               "plastic_deformation",
               "permanent deformation: below the deepest point the bed answers through a stiff elastic branch",
               "F_n = F_peak - k_u (z_max - z) while unloading",
               "spring",
               true,
               [](RomTerrainConfig& c) -> bool& { return c.plasticity.enabled; },
               {{"unloading_stiffness", "N/m", Interval::OpenClosed(0.0, kMaxUnloadingStiffness), 1e6, true,
                 S::kDivided, [](RomTerrainConfig& c) -> double& { return c.plasticity.unloading_stiffness_N_per_m; }}},
               [](const RomTerrainConfig& c, bool add, RomTerrainLaws& laws) {
                 PlasticUnloading law(c.plasticity.unloading_stiffness_N_per_m);
                 if (add) laws.plasticity = law;
               }});
  t.push_back({"damper",
               "viscous_damping",
               "viscous resistance proportional to the intrusion speed",
               "F_n = c v",
               "",
               true,
               [](RomTerrainConfig& c) -> bool& { return c.damper.enabled; },
               {{"damping", "N s/m", Interval::Closed(0.0, kMaxDamping), 1.0, true, S::kDivided,
                 [](RomTerrainConfig& c) -> double& { return c.damper.damping_Ns_per_m; }}},
               [](const RomTerrainConfig& c, bool add, RomTerrainLaws& laws) {
                 ViscousDamper law(c.damper.damping_Ns_per_m);
                 if (add) laws.damper = law;
               }});
  t.push_back({"inertial",
               "velocity_squared_drag",
               "inertial drag: momentum handed to the grains ahead while moving in (Katsuragi-Durian)",
               "F_n = (b0 + b1 z_max) v^2 while moving in",
               "",
               true,
               [](RomTerrainConfig& c) -> bool& { return c.inertial.enabled; },
               {{"drag", "N s^2/m^2", Interval::Closed(0.0, kMaxDrag), 100.0, true, S::kDivided,
                 [](RomTerrainConfig& c) -> double& { return c.inertial.drag_Ns2_per_m2; }},
                // The term is the rate-dependent drag alone: its growth with depth is a refinement, not this term.
                {"depth_gain", "N s^2/m^3", Interval::Closed(0.0, kMaxDepthGain), 0.0, false, S::kDivided,
                 [](RomTerrainConfig& c) -> double& { return c.inertial.depth_gain_Ns2_per_m3; }}},
               [](const RomTerrainConfig& c, bool add, RomTerrainLaws& laws) {
                 InertialDrag law(c.inertial.drag_Ns2_per_m2, c.inertial.depth_gain_Ns2_per_m3);
                 if (add) laws.inertial = law;
               }});
  t.push_back({"added_mass",
               "added_mass",
               "co-moving grains whose mass grows with depth (the added-mass region)",
               "m_a = k z: reaction m_a a + k v^2 while moving in",
               "",
               false,
               [](RomTerrainConfig& c) -> bool& { return c.added_mass.enabled; },
               {{"mass_per_depth", "kg/m", Interval::Closed(0.0, kMaxMassPerDepth), 1.0, true, S::kDivided,
                 [](RomTerrainConfig& c) -> double& { return c.added_mass.mass_per_depth_kg_per_m; }}},
               [](const RomTerrainConfig& c, bool add, RomTerrainLaws& laws) {
                 AddedMass law(c.added_mass.mass_per_depth_kg_per_m);
                 if (add) laws.added_mass = law;
               }});
  t.push_back(
      {"friction",
       "",
       "Coulomb friction on the bottom face: fixed, a table in the intrusion angle, or mu_max cos(theta)^exponent",
       "|F_t| <= mu N",
       "",
       true,
       [](RomTerrainConfig& c) -> bool& { return c.friction.enabled; },
       {{"mu", "", Interval::Closed(0.0, kMaxMu), 0.5, true, S::kWhole,
         [](RomTerrainConfig& c) -> double& { return c.friction.mu; },
         [](const RomTerrainConfig& c) { return c.friction.mode == "fixed"; }},
        {"mu_max", "", Interval::Closed(0.0, kMaxMu), 0.5, true, S::kWhole,
         [](RomTerrainConfig& c) -> double& { return c.friction.mu_max; },
         [](const RomTerrainConfig& c) { return c.friction.mode == "power"; }},
        {"exponent", "", Interval::OpenClosed(0.0, kMaxExponent), 1.0, true, S::kWhole,
         [](RomTerrainConfig& c) -> double& { return c.friction.exponent; },
         [](const RomTerrainConfig& c) { return c.friction.mode == "power"; }}},
       [](const RomTerrainConfig& c, bool add, RomTerrainLaws& laws) {
         const CoulombFriction fixed =
             UnderKey("terrain.friction.mu", [&] { return CoulombFriction::Fixed(c.friction.mu); });
         const CoulombFriction table = UnderKey("terrain.friction.table", [&] {
           std::vector<double> rad;
           for (double deg : c.friction.table_angle_deg) rad.push_back(core::DegToRad(deg));
           return CoulombFriction::Table(FrictionTable(rad, c.friction.table_mu));
         });
         const CoulombFriction power = UnderKey(
             "terrain.friction", [&] { return CoulombFriction::Power(c.friction.mu_max, c.friction.exponent); });
         if (add) laws.friction = c.friction.mode == "table" ? table : c.friction.mode == "power" ? power : fixed;
       },
       ReadFriction,
       WriteFriction});
  return t;
}

const std::vector<std::string>& PhaseNames() {
  static const std::vector<std::string> names{"moving_in", "moving_out"};
  return names;
}

std::vector<std::string> FeatureNames() {
  std::vector<std::string> names;
  for (const FeatureSpec& f : FeatureTable()) names.push_back(f.name);
  return names;
}

ExtraTerm ReadExtraTerm(YamlReader& r) {
  const std::string name = r.String("name", "", {});
  const std::string direction = r.String("direction", "normal", {"normal", "tangential"});
  std::vector<Feature> features;
  for (const std::string& f : r.StringList("features", {}, FeatureNames())) features.push_back(ParseFeature(f));
  const double coefficient = r.Number("coefficient", Interval::Any(), "");
  const std::vector<std::string> phases = r.StringList("phases", PhaseNames(), PhaseNames());
  r.RejectUnknownKeys();
  auto has = [&](const char* p) { return std::find(phases.begin(), phases.end(), p) != phases.end(); };
  return UnderKey(r.path(), [&] {
    return ExtraTerm(name, ParseDirection(direction), features, coefficient, has("moving_in"), has("moving_out"));
  });
}

YAML::Node ExtraTermYaml(const ExtraTerm& t) {
  YAML::Node n;
  n["name"] = t.name();
  n["direction"] = DirectionName(t.direction());
  YAML::Node f(YAML::NodeType::Sequence);
  for (Feature x : t.features()) f.push_back(std::string(SpecOf(x).name));
  f.SetStyle(YAML::EmitterStyle::Flow);
  n["features"] = f;
  n["coefficient"] = core::YamlNumber(t.coefficient());
  YAML::Node p(YAML::NodeType::Sequence);
  if (t.acts_moving_in()) p.push_back(std::string("moving_in"));
  if (t.acts_moving_out()) p.push_back(std::string("moving_out"));
  p.SetStyle(YAML::EmitterStyle::Flow);
  n["phases"] = p;
  return n;
}

}  // namespace

const std::vector<RomLawSpec>& RomLawTable() {
  static const std::vector<RomLawSpec> table = BuildTable();
  return table;
}

const RomLawSpec* FindLaw(const std::string& key) {
  for (const RomLawSpec& l : RomLawTable()) {
    if (key == l.key) return &l;
  }
  return nullptr;
}

const RomLawSpec* LawOfTerm(const std::string& term) {
  for (const RomLawSpec& l : RomLawTable()) {
    if (*l.term != '\0' && term == l.term) return &l;
  }
  return nullptr;
}

std::string ParameterName(const RomLawSpec& law, const RomParameterSpec& p) {
  return std::string(law.key) + "." + p.key;
}

bool FindParameter(const std::string& name, const RomLawSpec** law, const RomParameterSpec** p) {
  for (const RomLawSpec& l : RomLawTable()) {
    for (const RomParameterSpec& q : l.parameters) {
      if (name == ParameterName(l, q)) {
        *law = &l;
        *p = &q;
        return true;
      }
    }
  }
  return false;
}

int FindExtraTerm(const RomTerrainConfig& config, const std::string& name) {
  for (std::size_t i = 0; i < config.extra_terms.size(); ++i) {
    if (config.extra_terms[i].name() == name) return static_cast<int>(i);
  }
  return -1;
}

RomTerrainConfig ReadRomTerrainConfig(YamlReader r) {
  RomTerrainConfig c;
  for (const RomLawSpec& law : RomLawTable()) {
    YamlReader s = r.Child(law.key);
    law.enabled(c) = s.Bool("enabled", law.enabled(c));
    for (const RomParameterSpec& p : law.parameters) p.slot(c) = s.Number(p.key, p.slot(c), p.range, p.unit);
    if (law.read_more) law.read_more(s, c);
    s.RejectUnknownKeys();
  }
  for (YamlReader& t : r.ChildList("extra_terms")) {
    ExtraTerm term = ReadExtraTerm(t);
    if (FindExtraTerm(c, term.name()) >= 0) {
      throw ConfigError("config '" + t.path() + ".name' is '" + term.name() +
                        "', the name of an earlier extra term; expected a name of its own");
    }
    c.extra_terms.push_back(std::move(term));
  }
  r.RejectUnknownKeys();
  return c;
}

YAML::Node ToYaml(const RomTerrainConfig& c) {
  YAML::Node terrain;
  for (const RomLawSpec& law : RomLawTable()) {
    YAML::Node s = terrain[law.key];
    s["enabled"] = IsEnabled(law, c);
    for (const RomParameterSpec& p : law.parameters) s[p.key] = core::YamlNumber(ValueOf(p, c));
    if (law.write_more) law.write_more(c, s);
  }
  if (!c.extra_terms.empty()) {
    YAML::Node list(YAML::NodeType::Sequence);
    for (const ExtraTerm& t : c.extra_terms) list.push_back(ExtraTermYaml(t));
    terrain["extra_terms"] = list;
  }
  return terrain;
}

RomTerrainLaws MakeRomTerrainLaws(const RomTerrainConfig& c) {
  // Every coefficient is validated, enabled or not: a disabled law keeps values a later fit may start from.
  RomTerrainLaws laws;
  for (const RomLawSpec& law : RomLawTable()) {
    UnderKey("terrain." + std::string(law.key), [&] { law.build(c, IsEnabled(law, c), laws); });
  }
  laws.extra = c.extra_terms;
  return laws;
}

RomTerrainConfig ShareAmong(const RomTerrainConfig& config, int segments) {
  core::RequireIn("sole segments", segments, Interval::Closed(1.0, 1000.0));
  RomTerrainConfig c = config;
  const double f = 1.0 / segments;
  for (const RomLawSpec& law : RomLawTable()) {
    for (const RomParameterSpec& p : law.parameters) {
      if (p.share == SegmentShare::kDivided) p.slot(c) *= f;
    }
  }
  for (ExtraTerm& t : c.extra_terms) {
    if (t.direction() == TermDirection::kNormal) t = t.WithCoefficient(t.coefficient() * f);
  }
  return c;
}

}  // namespace granular_hopper::rom

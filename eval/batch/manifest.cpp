#include "eval/batch/manifest.h"

#include <set>

#include "core/error.h"

namespace jr::batch {
namespace fs = std::filesystem;
namespace {

fs::path Resolve(const fs::path& base_dir, const std::string& p) {
  const fs::path path(p);
  return (path.is_absolute() ? path : base_dir / path).lexically_normal();
}

SequenceSpec ParseSequence(const Json& j, const std::string& where, const fs::path& base_dir) {
  SequenceSpec s;
  std::string path;
  if (j.is_string()) {
    path = j.get<std::string>();
    const fs::path abs = Resolve(base_dir, path);
    s.is_scene = abs.extension() == ".json" && !fs::is_directory(abs);
  } else {
    JsonFields f(j, where);
    const bool has_scene = f.Has("scene"), has_path = f.Has("path");
    JR_CHECK(has_scene != has_path, where,
             ": give exactly one of \"scene\" (a scene file to render) "
             "or \"path\" (a sequence folder)");
    s.is_scene = has_scene;
    path = f.String(has_scene ? "scene" : "path");
    s.name = f.String("name", "");
    if (f.Has("seed")) {
      JR_CHECK(s.is_scene, f.Where("seed"), ": only scenes are rendered with a seed");
      const long long seed = f.Int("seed");
      JR_CHECK(seed >= 0, f.Where("seed"), ": must be >= 0");
      s.render_seed = seed;
    }
    if (f.Has("frames")) {
      JR_CHECK(s.is_scene, f.Where("frames"), ": only scenes are rendered with a frame count");
      const long long n = f.Int("frames");
      JR_CHECK(n >= 1 && n <= 100000, f.Where("frames"), ": must be in [1, 100000]");
      s.frames = static_cast<int>(n);
    }
    s.noise = f.Bool("noise", true);
    JR_CHECK(s.is_scene || s.noise, f.Where("noise"), ": only scenes are rendered with noise");
    f.Finish();
  }
  JR_CHECK(!path.empty(), where, ": empty path");
  s.path = Resolve(base_dir, path);
  if (s.is_scene) {
    JR_CHECK(fs::is_regular_file(s.path), where, ": scene file ", s.path.string(), " not found");
  } else {
    JR_CHECK(fs::is_directory(s.path), where, ": sequence folder ", s.path.string(), " not found");
    JR_CHECK(fs::exists(s.path / "rgb.txt"), where, ": ", s.path.string(),
             " is not a sequence folder (no rgb.txt)");
  }
  if (s.name.empty()) {
    s.name = s.path.stem().string();
    if (!s.is_scene) s.name = s.path.filename().string();
    if (s.frames) s.name += "@" + std::to_string(*s.frames);
    if (s.render_seed) s.name += "#" + std::to_string(*s.render_seed);
  }
  for (char c : s.name) {
    JR_CHECK(c != ',' && c != '\n' && c != '"', where, ": name \"", s.name,
             "\" may not contain commas, quotes or newlines");
  }
  return s;
}

// {"a": {"b": v}} from "a.b" and v, rejecting empty components.
Json NestedOverride(const std::string& key, const Json& value, const std::string& where) {
  Json over = value;
  size_t end = key.size();
  while (true) {
    const size_t dot = end == 0 ? std::string::npos : key.rfind('.', end - 1);
    const size_t begin = dot == std::string::npos ? 0 : dot + 1;
    const std::string part = key.substr(begin, end - begin);
    JR_CHECK(!part.empty(), where, ": empty component in the key \"", key, "\"");
    Json wrap = Json::object();
    wrap[part] = over;
    over = wrap;
    if (dot == std::string::npos) break;
    end = dot;
  }
  return over;
}

}  // namespace

Manifest LoadManifest(const fs::path& file) {
  Manifest m;
  m.file = fs::absolute(file).lexically_normal();
  JR_CHECK(fs::is_regular_file(m.file), m.file.string(), ": manifest not found");
  const Json j = LoadJsonFile(m.file);
  const std::string src = m.file.string();
  const fs::path base_dir = m.file.parent_path();
  JsonFields f(j, src + ": manifest");
  m.name = f.String("name", m.file.stem().string());

  const Json& seqs = f.Raw("sequences");
  JR_CHECK(seqs.is_array() && !seqs.empty(), f.Where("sequences"),
           ": expected a non-empty array of sequence folders or scene files");
  std::set<std::string> names;
  Json canonical_seqs = Json::array();
  for (size_t i = 0; i < seqs.size(); ++i) {
    const std::string where = f.Where("sequences") + "[" + std::to_string(i) + "]";
    SequenceSpec s = ParseSequence(seqs[i], where, base_dir);
    JR_CHECK(names.insert(s.name).second, where, ": duplicate sequence name \"", s.name,
             "\" (give each entry a \"name\")");
    canonical_seqs.push_back({{"name", s.name},
                              {"path", s.path.string()},
                              {"scene", s.is_scene},
                              {"seed", s.render_seed ? Json(*s.render_seed) : Json()},
                              {"frames", s.frames ? Json(*s.frames) : Json()},
                              {"noise", s.noise}});
    m.sequences.push_back(std::move(s));
  }

  if (f.Has("config")) {
    const Json& c = f.Raw("config");
    if (c.is_string()) {
      const fs::path cfg = Resolve(base_dir, c.get<std::string>());
      JR_CHECK(fs::is_regular_file(cfg), f.Where("config"), ": config file ", cfg.string(),
               " not found");
      m.config = LoadJsonFile(cfg);
      JR_CHECK(m.config.is_object(), cfg.string(), ": expected a JSON object");
    } else {
      JR_CHECK(c.is_object(), f.Where("config"),
               ": expected a config file name or an object of overrides, got ", c.type_name());
      m.config = c;
    }
  }

  if (f.Has("grid")) {
    const Json& g = f.Raw("grid");
    JR_CHECK(g.is_object(), f.Where("grid"), ": expected an object {\"key.path\": [values...]}");
    for (auto it = g.begin(); it != g.end(); ++it) {
      const std::string where = f.Where("grid") + "." + it.key();
      JR_CHECK(it.value().is_array() && !it.value().empty(), where,
               ": expected a non-empty array of values");
      std::vector<Json> values(it.value().begin(), it.value().end());
      for (size_t i = 0; i < values.size(); ++i) {
        JR_CHECK(!values[i].is_null(), where, "[", i, "]: null is not a value");
        for (size_t k = 0; k < i; ++k) {
          JR_CHECK(values[k] != values[i], where, "[", i, "]: duplicate value ", values[i].dump());
        }
      }
      NestedOverride(it.key(), Json(0), where);  // checks the key's shape
      m.grid.emplace_back(it.key(), std::move(values));
    }
  }

  if (f.Has("set")) {
    const Json& s = f.Raw("set");
    JR_CHECK(s.is_array(), f.Where("set"), ": expected an array of \"key=value\" strings");
    for (size_t i = 0; i < s.size(); ++i) {
      JR_CHECK(s[i].is_string() && s[i].get<std::string>().find('=') != std::string::npos,
               f.Where("set"), "[", i, "]: expected a \"key=value\" string");
      m.set.push_back(s[i].get<std::string>());
    }
  }

  if (f.Has("seeds")) {
    const Json& s = f.Raw("seeds");
    JR_CHECK(s.is_array() && !s.empty(), f.Where("seeds"),
             ": expected a non-empty array of integers >= 0");
    m.seeds.clear();
    std::set<int64_t> seen;
    for (size_t i = 0; i < s.size(); ++i) {
      JR_CHECK(s[i].is_number_integer() && s[i].get<int64_t>() >= 0, f.Where("seeds"), "[", i,
               "]: expected an integer >= 0, got ", s[i].dump());
      JR_CHECK(seen.insert(s[i].get<int64_t>()).second, f.Where("seeds"), "[", i,
               "]: duplicate seed");
      m.seeds.push_back(s[i].get<int64_t>());
    }
  }

  const long long repeats = f.Int("repeats", 1);
  JR_CHECK(repeats >= 1 && repeats <= 100, f.Where("repeats"), ": must be in [1, 100]");
  m.repeats = static_cast<int>(repeats);
  m.timeout_s = f.Number("timeout_s", 0);
  JR_CHECK(m.timeout_s >= 0, f.Where("timeout_s"), ": must be >= 0 (0: no timeout)");

  if (f.Has("eval_args")) {
    const Json& e = f.Raw("eval_args");
    JR_CHECK(e.is_array(), f.Where("eval_args"), ": expected an array of strings");
    for (size_t i = 0; i < e.size(); ++i) {
      JR_CHECK(e[i].is_string(), f.Where("eval_args"), "[", i, "]: expected a string");
      m.eval_args.push_back(e[i].get<std::string>());
    }
  }
  const std::string cache = f.String("cache_dir", "");
  if (!cache.empty()) m.cache_dir = Resolve(base_dir, cache);
  f.Finish();

  Json grid = Json::object();
  for (const auto& [k, v] : m.grid) grid[k] = v;
  Json seeds = Json::array();
  for (const auto& s : m.seeds) seeds.push_back(s ? Json(*s) : Json());
  m.canonical = {{"sequences", canonical_seqs},
                 {"config", m.config},
                 {"grid", grid},
                 {"set", m.set},
                 {"seeds", seeds},
                 {"repeats", m.repeats},
                 {"eval_args", m.eval_args}};
  return m;
}

std::vector<Json> ExpandGrid(const Manifest& m) {
  std::vector<Json> points = {Json::object()};
  for (const auto& [key, values] : m.grid) {
    std::vector<Json> next;
    for (const Json& p : points) {
      for (const Json& v : values) {
        Json q = p;
        q[key] = v;
        next.push_back(std::move(q));
      }
    }
    points = std::move(next);
  }
  return points;
}

Json ResolveConfig(const Json& defaults, const Manifest& m, const Json& grid_point,
                   const std::vector<std::string>& extra_sets) {
  const std::string src = m.file.string();
  Json config = defaults;
  MergeStrict(config, m.config, src + ": config");
  for (auto it = grid_point.begin(); it != grid_point.end(); ++it) {
    size_t index = 0;
    for (const auto& [key, values] : m.grid) {
      if (key != it.key()) continue;
      for (size_t i = 0; i < values.size(); ++i) {
        if (values[i] == it.value()) index = i;
      }
    }
    const std::string where = src + ": grid." + it.key() + "[" + std::to_string(index) + "]";
    MergeStrict(config, NestedOverride(it.key(), it.value(), where), where);
  }
  for (size_t i = 0; i < m.set.size(); ++i) {
    try {
      ApplySetOverride(config, m.set[i]);
    } catch (const Error& e) {
      JR_FAIL(src, ": set[", i, "]: ", e.what());
    }
  }
  for (const auto& s : extra_sets) ApplySetOverride(config, s);
  return config;
}

std::string FormatOverrides(const Json& grid_point) {
  std::string out;
  for (auto it = grid_point.begin(); it != grid_point.end(); ++it) {
    if (!out.empty()) out += ";";
    out += it.key() + "=" + it.value().dump();
  }
  return out;
}

}  // namespace jr::batch

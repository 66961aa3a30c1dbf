// Parameter studies: expansion, member states, the local scheduler and the Slurm emitter.
#include "study/study.hpp"

#include <fnmatch.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include <toml++/toml.h>
#include <nlohmann/json.hpp>

#include "case/case_loader.hpp"
#include "case/case_writer.hpp"
#include "case/toml_reader.hpp"
#include "run/checkpoint.hpp"
#include "run/provenance.hpp"

namespace greenmps {

namespace {

namespace fs = std::filesystem;
using toml_reader::Origins;
using toml_reader::TableReader;

constexpr std::size_t kMaxStudyBytes = 1 << 20;
constexpr std::size_t kMaxMembers = 10000;

/// A node's value as TOML text for an override, or "" when it is not a scalar or a flat array.
std::string tomlText(const toml::node& node) {
  if (const auto* s = node.as_string()) {
    std::ostringstream os;
    os << toml::value<std::string>(s->get());
    return os.str();
  }
  if (const auto* i = node.as_integer()) return std::to_string(i->get());
  if (const auto* f = node.as_floating_point()) return toml_reader::formatNumber(f->get());
  if (const auto* b = node.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* a = node.as_array()) {
    std::string s = "[";
    for (std::size_t k = 0; k < a->size(); ++k) {
      const std::string e = tomlText(*a->get(k));
      if (e.empty() || a->get(k)->is_array()) return "";
      s += (k ? ", " : "") + e;
    }
    return s + "]";
  }
  return "";
}

/// The automatic label of a value: strings as they are, numbers as their shortest text.
std::string autoLabel(const toml::node& node) {
  if (const auto* s = node.as_string()) return s->get();
  std::string t = tomlText(node);
  std::replace(t.begin(), t.end(), '.', 'p');
  return t;
}

bool safeLabel(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '+' ||
           c == '.';
  });
}

struct Axis {
  std::vector<std::string> keys;                 // one, or several set together
  std::vector<std::vector<std::string>> values;  // per value: one TOML text per key
  std::vector<std::string> labels;
};

Axis readAxis(const TableReader& r) {
  r.expectKeys({"key", "values", "labels"});
  Axis axis;
  const toml::node& key = r.required("key");
  const Origins& o = r.origins();
  if (const auto* s = key.as_string()) {
    axis.keys.push_back(s->get());
  } else if (const auto* a = key.as_array()) {
    for (const auto& k : *a) {
      if (!k.is_string()) o.fail(&k, r.path("key") + " must be a string or an array of strings");
      axis.keys.push_back(k.as_string()->get());
    }
  } else {
    o.fail(&key, r.path("key") + " must be a string (a dotted case key) or an array of them");
  }
  if (axis.keys.empty()) o.fail(&key, r.path("key") + " must name at least one case key");
  for (const auto& k : axis.keys) {
    if (k.empty() || k.find('=') != std::string::npos || k.front() == '.' || k.back() == '.') {
      o.fail(&key, r.path("key") + ": \"" + k + "\" is not a dotted case key (e.g. time.step)");
    }
  }
  const toml::node& values = r.required("values");
  const auto* arr = values.as_array();
  if (!arr || arr->empty()) {
    o.fail(&values, r.path("values") + " must be a non-empty array of values");
  }
  for (const auto& v : *arr) {
    std::vector<std::string> texts;
    if (axis.keys.size() == 1) {
      texts.push_back(tomlText(v));
    } else {
      const auto* tuple = v.as_array();
      if (!tuple || tuple->size() != axis.keys.size()) {
        o.fail(&v, r.path("values") + ": with " + std::to_string(axis.keys.size()) +
                       " keys each value must be an array of " + std::to_string(axis.keys.size()) +
                       " values, one per key");
      }
      for (const auto& e : *tuple) texts.push_back(tomlText(e));
    }
    for (const auto& t : texts) {
      if (t.empty()) {
        o.fail(&v, r.path("values") + ": a value must be a string, number, boolean or flat array");
      }
    }
    axis.values.push_back(std::move(texts));
    const toml::node& first = axis.keys.size() == 1 ? v : *v.as_array()->get(0);
    axis.labels.push_back(autoLabel(first));
  }
  if (const toml::node* labels = r.get("labels")) {
    const auto* la = labels->as_array();
    if (!la || la->size() != arr->size()) {
      o.fail(labels, r.path("labels") + " must be an array of " + std::to_string(arr->size()) +
                         " strings, one per value");
    }
    for (std::size_t k = 0; k < la->size(); ++k) {
      const auto* s = la->get(k)->as_string();
      if (!s) o.fail(la->get(k), r.path("labels") + " must hold strings");
      axis.labels[k] = s->get();
    }
  }
  for (std::size_t k = 0; k < axis.labels.size(); ++k) {
    if (!safeLabel(axis.labels[k])) {
      const toml::node* at = r.get("labels") ? r.get("labels") : &values;
      o.fail(at, r.path("labels") + ": \"" + axis.labels[k] +
                     "\" cannot be part of a folder name (letters, digits and "
                     "- _ + . only, at most 64); give the axis labels = [...]");
    }
  }
  return axis;
}

std::vector<std::string> readSetList(const TableReader& r) {
  std::vector<std::string> out;
  const toml::node* node = r.get("set");
  if (!node) return out;
  const auto* a = node->as_array();
  if (!a) r.fail("set", r.path("set") + " must be an array of \"KEY=VALUE\" strings");
  for (const auto& e : *a) {
    const auto* s = e.as_string();
    if (!s || s->get().find('=') == std::string::npos) {
      r.origins().fail(&e, r.path("set") + " must hold \"KEY=VALUE\" strings (as --set)");
    }
    out.push_back(s->get());
  }
  return out;
}

}  // namespace

Study loadStudyFromString(const std::string& text, const std::string& source_name,
                          const fs::path& folder) {
  if (text.size() > kMaxStudyBytes) {
    throw CaseError(source_name, 0, "study file is too large (the limit is 1 MiB)");
  }
  toml::table root = toml_reader::parseDocument(text, source_name);
  Origins origins(source_name);
  const TableReader top(&root, "", "the study file", origins);
  top.expectKeys({"study", "matrix"});
  const TableReader st = top.subTable("study");
  st.expectKeys({"name", "description", "base", "output", "set"});
  Study study;
  study.file = source_name;
  study.name = st.requiredString("name");
  if (!safeLabel(study.name)) {
    st.fail("name", "study.name must be usable as a folder name (letters, digits, - _ + .)");
  }
  study.description = st.string("description", "");
  const std::string base = st.requiredString("base");
  if (base.empty()) st.fail("base", "study.base must name the base case file");
  study.base = fs::path(base).is_absolute() ? fs::path(base) : folder / base;
  std::error_code ec;
  if (!fs::is_regular_file(study.base, ec)) {
    st.fail("base", "study.base: no case file " + study.base.string() +
                        " (paths are relative to the study file's folder)");
  }
  const std::string output = st.string("output", "");
  study.output = output.empty()                   ? fs::path("runs") / study.name
                 : fs::path(output).is_absolute() ? fs::path(output)
                                                  : folder / output;
  const std::vector<std::string> study_set = readSetList(st);

  const auto matrices = top.tableArray("matrix");
  if (matrices.empty()) {
    top.failHere("the study has no [[matrix]]: give at least one, with [[matrix.axis]] tables");
  }
  std::map<std::string, int> names;
  for (const auto& m : matrices) {
    m.expectKeys({"set", "axis"});
    const std::vector<std::string> matrix_set = readSetList(m);
    std::vector<Axis> axes;
    for (const auto& a : m.tableArray("axis")) axes.push_back(readAxis(a));
    if (axes.empty()) m.failHere("a [[matrix]] needs at least one [[matrix.axis]]");
    std::size_t count = 1;
    for (const auto& a : axes) {
      count *= a.values.size();
      if (count > kMaxMembers) {
        m.failHere("this matrix expands to more than " + std::to_string(kMaxMembers) + " members");
      }
    }
    for (std::size_t n = 0; n < count; ++n) {
      StudyMember member;
      member.line = m.line();
      // First axis outermost: index digits from the last axis.
      std::vector<std::size_t> pick(axes.size());
      std::size_t rest = n;
      for (std::size_t a = axes.size(); a-- > 0;) {
        pick[a] = rest % axes[a].values.size();
        rest /= axes[a].values.size();
      }
      for (std::size_t a = 0; a < axes.size(); ++a) {
        const Axis& axis = axes[a];
        if (a) member.name += '-';
        member.name += axis.labels[pick[a]];
        for (std::size_t k = 0; k < axis.keys.size(); ++k)
          member.values.emplace_back(axis.keys[k], axis.values[pick[a]][k]);
      }
      // The member's own description first (the base case's names the base's configuration,
      // "no protection, h1/l0 = 32"), so that one the study file sets itself wins; then the
      // study's and the matrix's sets, the axis values and the name. The description names
      // the axis values and then the sets (the member's whole difference from the base; a
      // set description is left out of it). memberState ignores descriptions, so folders
      // written before a description changed stay complete.
      std::string what;
      for (const auto& [key, value] : member.values)
        what += (what.empty() ? "" : ", ") + key + "=" + value;
      std::string sets;
      for (const auto* list : {&study_set, &matrix_set})
        for (const auto& o : *list)
          if (o.rfind("case.description=", 0) != 0) sets += (sets.empty() ? "" : ", ") + o;
      if (!sets.empty()) what = what.empty() ? "with " + sets : what + " (with " + sets + ")";
      member.overrides = {"case.description=" +
                          tomlString("study " + study.name + ", member " + member.name +
                                     (what.empty() ? "" : ": " + what))};
      member.overrides.insert(member.overrides.end(), study_set.begin(), study_set.end());
      member.overrides.insert(member.overrides.end(), matrix_set.begin(), matrix_set.end());
      for (const auto& [key, value] : member.values) member.overrides.push_back(key + "=" + value);
      member.overrides.push_back("case.name=" + tomlString(member.name));
      if (const auto it = names.find(member.name); it != names.end()) {
        m.failHere("member name \"" + member.name + "\" is produced twice (first by the " +
                   "[[matrix]] at line " + std::to_string(it->second) +
                   "): give the axes labels = [...] that tell the members apart");
      }
      names.emplace(member.name, member.line);
      study.members.push_back(std::move(member));
      if (study.members.size() > kMaxMembers) {
        m.failHere("the study expands to more than " + std::to_string(kMaxMembers) + " members");
      }
    }
  }
  return study;
}

Study loadStudy(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw CaseError(path, 0, "cannot open study file (a folder)");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw CaseError(path, 0, std::string("cannot open study file (") + std::strerror(errno) + ")");
  std::string text;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxStudyBytes) break;
  }
  const fs::path folder = fs::path(path).parent_path();
  return loadStudyFromString(text, path, folder.empty() ? fs::path(".") : folder);
}

std::vector<CaseConfig> loadMembers(const Study& study) {
  std::vector<CaseConfig> configs;
  configs.reserve(study.members.size());
  for (const auto& m : study.members) {
    try {
      configs.push_back(loadCase(study.base.string(), m.overrides));
    } catch (const CaseError& e) {
      throw CaseError(study.file, m.line, "member " + m.name + ": " + e.what());
    }
  }
  return configs;
}

const char* stateName(MemberState s) {
  switch (s) {
    case MemberState::missing:
      return "to run";
    case MemberState::complete:
      return "complete";
    case MemberState::resumable:
      return "to resume";
    case MemberState::failed:
      return "failed";
    case MemberState::changed:
      return "changed";
  }
  return "?";
}

namespace {

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

}  // namespace

fs::path memberFolder(const Study& study, const StudyMember& m) {
  return study.output / m.name;
}

MemberState memberState(const Study& study, const StudyMember& member, const CaseConfig& config) {
  const fs::path dir = memberFolder(study, member);
  const std::string status = runStatus(dir);
  if (status.empty()) return MemberState::missing;
  if (readText(dir / "case.toml") != caseToToml(config)) {
    // Written by another greenmps version (a key added since, its default filled in now, or
    // the member's description), or with other checkpoint intervals (which change no
    // number, and which a resume accepts): the same case if it reads back to the same case.
    try {
      const fs::path file = dir / "case.toml";
      const CaseConfig old = loadCaseAsRun(readText(file), file.string());
      if (checkpointCaseText(old) != checkpointCaseText(config)) return MemberState::changed;
    } catch (const CaseError&) {
      return MemberState::changed;
    }
  }
  if (status == "completed") return MemberState::complete;
  if (status == "failed") return MemberState::failed;
  return hasCheckpoint(dir / "checkpoint") ? MemberState::resumable : MemberState::missing;
}

std::vector<std::size_t> selectMembers(const Study& study, const std::vector<std::string>& only) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < study.members.size(); ++i) {
    bool take = only.empty();
    for (const auto& pattern : only) {
      if (fnmatch(pattern.c_str(), study.members[i].name.c_str(), 0) == 0) take = true;
    }
    if (take) out.push_back(i);
  }
  return out;
}

}  // namespace greenmps

#include "common/config_loader.h"

#include <fmt/format.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "common/schedule.h"

namespace socnav::common {
namespace {

namespace pb = google::protobuf;

// A line starting with this begins an overlay layer.
constexpr char kOverlayMarker[] = "# socnav-overlay";

// The field name written before the last ':' on 1-based line `line` of `text`, if any.
std::string FieldOnLine(const std::string& text, int line) {
  std::istringstream lines(text);
  std::string current;
  for (int i = 0; i < line && std::getline(lines, current); ++i) {
  }
  std::size_t end = current.rfind(':');
  if (end == std::string::npos) return "";
  while (end > 0 && std::isspace(static_cast<unsigned char>(current[end - 1]))) --end;
  std::size_t begin = end;
  while (begin > 0 && (std::isalnum(static_cast<unsigned char>(current[begin - 1])) ||
                       current[begin - 1] == '_')) {
    --begin;
  }
  return current.substr(begin, end - begin);
}

// Keeps the parser's first error with its (1-based) position.
class FirstErrorCollector : public pb::io::ErrorCollector {
 public:
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    if (!message_.empty()) return;
    line_ = line + 1;
    column_ = column + 1;
    message_ = message;
  }
  bool has_error() const { return !message_.empty(); }
  // "source:line:col: field: message", naming the field written on the error's line when the
  // parser's own message does not (e.g. a value of the wrong type).
  std::string Format(const std::string& source, const std::string& text) const {
    const std::string field = FieldOnLine(text, line_);
    if (field.empty() || message_.find(field) != std::string::npos) {
      return fmt::format("{}:{}:{}: {}", source, line_, column_, message_);
    }
    return fmt::format("{}:{}:{}: {}: {}", source, line_, column_, field, message_);
  }

 private:
  int line_ = 0;
  int column_ = 0;
  std::string message_;
};

// Where a field was written in the text, for messages; "(default)" when it was not written.
struct FieldSite {
  const pb::TextFormat::ParseInfoTree* tree;
  const pb::Message* message;
  std::string path;  // dotted, e.g. "sim.num_agents"
};

// Where `field` (entry `index` of a repeated one, by default its first) was written.
std::string Position(const std::string& source, const FieldSite& site,
                     const pb::FieldDescriptor* field, int index = 0) {
  if (site.tree != nullptr) {
    const pb::TextFormat::ParseLocation loc =
        site.tree->GetLocation(field, field->is_repeated() ? index : -1);
    if (loc.line >= 0) return fmt::format("{}:{}:{}", source, loc.line + 1, loc.column + 1);
  }
  return fmt::format("{}: (default)", source);
}

// The numeric `field` of `msg` as a double; entry `index` of it when it is repeated.
double NumericValue(const pb::Message& msg, const pb::FieldDescriptor* field, int index = 0) {
  const pb::Reflection* r = msg.GetReflection();
  const bool repeated = field->is_repeated();
  switch (field->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_INT32:
      return repeated ? r->GetRepeatedInt32(msg, field, index) : r->GetInt32(msg, field);
    case pb::FieldDescriptor::CPPTYPE_INT64:
      return static_cast<double>(repeated ? r->GetRepeatedInt64(msg, field, index)
                                          : r->GetInt64(msg, field));
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      return repeated ? r->GetRepeatedUInt32(msg, field, index) : r->GetUInt32(msg, field);
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      return static_cast<double>(repeated ? r->GetRepeatedUInt64(msg, field, index)
                                          : r->GetUInt64(msg, field));
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      return repeated ? r->GetRepeatedFloat(msg, field, index) : r->GetFloat(msg, field);
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      return repeated ? r->GetRepeatedDouble(msg, field, index) : r->GetDouble(msg, field);
    default:
      return 0.0;
  }
}

bool IsNumeric(const pb::FieldDescriptor* field) {
  switch (field->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_INT32:
    case pb::FieldDescriptor::CPPTYPE_INT64:
    case pb::FieldDescriptor::CPPTYPE_UINT32:
    case pb::FieldDescriptor::CPPTYPE_UINT64:
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      return true;
    default:
      return false;
  }
}

// Throws unless `value`, written at `position` as `path`, is finite and within `opts`' range.
void CheckValue(const std::string& position, const std::string& path, double value,
                const pb::FieldOptions& opts) {
  if (!std::isfinite(value)) {
    throw ConfigError(
        fmt::format("{}: {}: must be a finite number, got {}", position, path, value));
  }
  if (opts.HasExtension(config::min) && value < opts.GetExtension(config::min)) {
    throw ConfigError(fmt::format("{}: {}: {} is below the minimum {}", position, path, value,
                                  opts.GetExtension(config::min)));
  }
  if (opts.HasExtension(config::max) && value > opts.GetExtension(config::max)) {
    throw ConfigError(fmt::format("{}: {}: {} is above the maximum {}", position, path, value,
                                  opts.GetExtension(config::max)));
  }
}

// Checks a written repeated field: at most (max_count) entries, and each numeric entry as
// CheckValue does, named path[i].
void CheckRepeated(const std::string& source, const FieldSite& site,
                   const pb::FieldDescriptor* field, const std::string& path) {
  const pb::Message& msg = *site.message;
  const int count = msg.GetReflection()->FieldSize(msg, field);
  const pb::FieldOptions& opts = field->options();
  if (opts.HasExtension(config::max_count) &&
      static_cast<uint64_t>(count) > opts.GetExtension(config::max_count)) {
    throw ConfigError(fmt::format("{}: {}: {} entries, at most {}", Position(source, site, field),
                                  path, count, opts.GetExtension(config::max_count)));
  }
  if (!IsNumeric(field)) return;
  for (int i = 0; i < count; ++i) {
    CheckValue(Position(source, site, field, i), fmt::format("{}[{}]", path, i),
               NumericValue(msg, field, i), opts);
  }
}

// Checks every written field of `msg` (recursively): numbers against their declared range,
// repeated fields against their entry count.
void CheckRanges(const std::string& source, const FieldSite& site) {
  const pb::Message& msg = *site.message;
  std::vector<const pb::FieldDescriptor*> fields;
  msg.GetReflection()->ListFields(msg, &fields);
  for (const pb::FieldDescriptor* field : fields) {
    const std::string path = site.path.empty() ? field->name() : site.path + "." + field->name();
    if (field->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE && !field->is_repeated()) {
      const pb::TextFormat::ParseInfoTree* sub =
          site.tree != nullptr ? site.tree->GetTreeForNested(field, -1) : nullptr;
      CheckRanges(source, {sub, &msg.GetReflection()->GetMessage(msg, field), path});
      continue;
    }
    if (field->is_repeated()) {
      CheckRepeated(source, site, field, path);
      continue;
    }
    if (!IsNumeric(field)) continue;
    CheckValue(Position(source, site, field), path, NumericValue(msg, field), field->options());
  }
}

// Throws when `lo_field` > `hi_field` (or >= when `strict`), naming the upper field's position.
void CheckOrdered(const std::string& source, const FieldSite& site, const char* lo_name,
                  const char* hi_name, bool strict) {
  const pb::Descriptor* d = site.message->GetDescriptor();
  const pb::FieldDescriptor* lo = d->FindFieldByName(lo_name);
  const pb::FieldDescriptor* hi = d->FindFieldByName(hi_name);
  const double a = NumericValue(*site.message, lo);
  const double b = NumericValue(*site.message, hi);
  if (a > b || (strict && a == b)) {
    const bool hi_written = site.message->GetReflection()->HasField(*site.message, hi);
    throw ConfigError(fmt::format("{}: {}.{}: {} must be {} {}.{} ({})",
                                  Position(source, site, hi_written ? hi : lo), site.path,
                                  hi_written ? hi_name : lo_name, b, strict ? "above" : "at least",
                                  site.path, lo_name, a));
  }
}

// The site of message field `name` of `parent`, the message at `site`, its path dotted on.
FieldSite Nested(const FieldSite& site, const pb::Message& parent, const char* name) {
  const pb::FieldDescriptor* f = parent.GetDescriptor()->FindFieldByName(name);
  const pb::TextFormat::ParseInfoTree* sub =
      site.tree != nullptr ? site.tree->GetTreeForNested(f, -1) : nullptr;
  return {sub, &parent.GetReflection()->GetMessage(parent, f),
          site.path.empty() ? name : site.path + "." + name};
}

// Throws "<position of site.field>: <site.path>.<field>: <what>".
[[noreturn]] void FailAt(const std::string& source, const FieldSite& site, const char* field,
                         const std::string& what) {
  throw ConfigError(
      fmt::format("{}: {}.{}: {}",
                  Position(source, site, site.message->GetDescriptor()->FindFieldByName(field)),
                  site.path, field, what));
}

// The rules of mbpo.schedule STRICT: real items to count updates by, and a warm-up that lets the
// world model train before the learner, which waits for imagined data, must start.
void CheckSchedule(const std::string& source, const config::Config& cfg, const FieldSite& root) {
  if (!StrictSchedule(cfg)) return;
  const FieldSite mbpo = Nested(root, cfg, "mbpo");
  const FieldSite replay = Nested(root, cfg, "replay");
  if (RealItemsPerUpdate(cfg) == 0) {
    FailAt(source, mbpo, "real_ratio",
           fmt::format("{} x td3.batch_size {} rounds to no real item per update; the STRICT "
                       "schedule counts updates by their real items",
                       cfg.mbpo().real_ratio(), cfg.td3().batch_size()));
  }
  if (RealItemsPerUpdate(cfg) < cfg.td3().batch_size() &&
      cfg.replay().min_size_to_sample() < cfg.mbpo().warmup_steps()) {
    FailAt(source, replay, "min_size_to_sample",
           fmt::format("{} is below mbpo.warmup_steps {}: under the STRICT schedule the learner "
                       "waits for the world model, which trains once the warm-up is stored, so "
                       "the warm-up must fit before the first update",
                       cfg.replay().min_size_to_sample(), cfg.mbpo().warmup_steps()));
  }
}

// run.name names a folder under run.output_dir, and the folders a run keeps under its run
// directory stay there: a plain name, and relative paths without "..".
void CheckPaths(const std::string& source, const config::Config& cfg, const FieldSite& root) {
  const std::string& name = cfg.run().name();
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos) {
    FailAt(source, Nested(root, cfg, "run"), "name",
           fmt::format("\"{}\" must be a plain folder name (no '/', not \".\" or \"..\"): the "
                       "run directory is run.output_dir/run.name",
                       name));
  }
  const auto check_under_run_dir = [&](const char* parent, const char* field,
                                       const std::string& path) {
    const std::filesystem::path p(path);
    const bool escapes = std::any_of(p.begin(), p.end(), [](const auto& c) { return c == ".."; });
    if (path.empty() || (p.is_relative() && escapes)) {
      FailAt(source, Nested(root, cfg, parent), field,
             fmt::format("\"{}\" must name a folder under the run directory (relative, without "
                         "\"..\") or be absolute",
                         path));
    }
  };
  check_under_run_dir("replay", "directory", cfg.replay().directory());
  check_under_run_dir("learner", "checkpoint_dir", cfg.learner().checkpoint_dir());
  check_under_run_dir("modelserver", "checkpoint_dir", cfg.modelserver().checkpoint_dir());
}

// Rules that span fields.
void CheckConsistency(const std::string& source, const config::Config& cfg,
                      const pb::TextFormat::ParseInfoTree* tree) {
  const FieldSite root{tree, &cfg, ""};
  const FieldSite sim = Nested(root, cfg, "sim");
  CheckOrdered(source, sim, "agent_radius_min_m", "agent_radius_max_m", false);
  CheckOrdered(source, sim, "obstacle_size_min_m", "obstacle_size_max_m", false);
  const FieldSite pedestrians = Nested(sim, cfg.sim(), "pedestrians");
  CheckOrdered(source, pedestrians, "radius_min_m", "radius_max_m", false);
  CheckOrdered(source, pedestrians, "preferred_speed_min", "preferred_speed_max", false);
  const FieldSite laser = Nested(root, cfg, "laser");
  CheckOrdered(source, laser, "fov_min_deg", "fov_max_deg", true);
  CheckOrdered(source, laser, "range_min_m", "range_max_m", true);
  const FieldSite map = Nested(root, cfg, "map");
  if (cfg.map().dilation_px() % 2 == 0) {
    throw ConfigError(fmt::format(
        "{}: map.dilation_px: {} must be odd (a centred kernel)",
        Position(source, map, cfg.map().GetDescriptor()->FindFieldByName("dilation_px")),
        cfg.map().dilation_px()));
  }
  const double min_side = std::min(cfg.sim().arena_width_m(), cfg.sim().arena_height_m());
  if (2.0 * cfg.sim().agent_radius_max_m() >= min_side) {
    throw ConfigError(fmt::format(
        "{}: sim.agent_radius_max_m: agents of radius {} do not fit a {} m arena",
        Position(source, sim, cfg.sim().GetDescriptor()->FindFieldByName("agent_radius_max_m")),
        cfg.sim().agent_radius_max_m(), min_side));
  }
  CheckSchedule(source, cfg, root);
  CheckPaths(source, cfg, root);
}

// The text's layers: the base, then one per overlay marker line, each the whole text with the
// other layers' lines blanked so that parse errors and positions keep the file's line numbers.
std::vector<std::string> SplitLayers(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::vector<std::size_t> starts{0};
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].rfind(kOverlayMarker, 0) == 0) starts.push_back(i);
  }
  std::vector<std::string> layers;
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const std::size_t end = k + 1 < starts.size() ? starts[k + 1] : lines.size();
    std::string layer;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      if (i >= starts[k] && i < end) layer += lines[i];
      layer += '\n';
    }
    layers.push_back(std::move(layer));
  }
  return layers;
}

// Clears every repeated field of `base` (recursively) that `overlay` gives, so that merging the
// overlay replaces lists instead of appending to them.
void ClearRepeatedGivenIn(const pb::Message& overlay, pb::Message* base) {
  std::vector<const pb::FieldDescriptor*> fields;
  overlay.GetReflection()->ListFields(overlay, &fields);
  for (const pb::FieldDescriptor* field : fields) {
    if (field->is_repeated()) {
      base->GetReflection()->ClearField(base, field);
    } else if (field->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      ClearRepeatedGivenIn(overlay.GetReflection()->GetMessage(overlay, field),
                           base->GetReflection()->MutableMessage(base, field));
    }
  }
}

}  // namespace

config::Config ParseConfig(const std::string& text, const std::string& source) {
  const std::vector<std::string> layers = SplitLayers(text);
  config::Config cfg;
  pb::TextFormat::ParseInfoTree base_tree;
  for (std::size_t i = 0; i < layers.size(); ++i) {
    config::Config layer;
    pb::TextFormat::ParseInfoTree layer_tree;
    pb::TextFormat::ParseInfoTree* tree = i == 0 ? &base_tree : &layer_tree;
    pb::TextFormat::Parser parser;
    FirstErrorCollector errors;
    parser.RecordErrorsTo(&errors);
    parser.WriteLocationsTo(tree);
    if (!parser.ParseFromString(layers[i], &layer)) {
      throw ConfigError(errors.has_error() ? errors.Format(source, text)
                                           : fmt::format("{}: cannot be parsed", source));
    }
    CheckRanges(source, {tree, &layer, ""});
    ClearRepeatedGivenIn(layer, &cfg);
    cfg.MergeFrom(layer);
  }
  // Positions name the base text's fields (an overlay's ones are checked above).
  CheckConsistency(source, cfg, layers.size() == 1 ? &base_tree : nullptr);
  return cfg;
}

config::Config LoadConfig(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    // An ifstream opens a directory and reads nothing: the defaults would load silently.
    throw ConfigError(fmt::format("{}: is a directory, not a config file", path));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(fmt::format("{}: cannot open config file", path));
  std::ostringstream text;
  text << in.rdbuf();
  return ParseConfig(text.str(), path);
}

std::string ConfigToText(const config::Config& cfg) {
  pb::TextFormat::Printer printer;
  std::string out;
  printer.PrintToString(cfg, &out);
  return out;
}

}  // namespace socnav::common

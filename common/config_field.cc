#include "common/config_field.h"

#include <fmt/format.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/text_format.h>

#include <cstddef>
#include <vector>

#include "common/config_loader.h"

namespace socnav::common {
namespace {

namespace pb = google::protobuf;

// The parts of `path` between its dots (empty ones too: "a..b" has three).
std::vector<std::string> SplitPath(const std::string& path) {
  std::vector<std::string> parts;
  std::size_t begin = 0;
  for (std::size_t dot = path.find('.'); dot != std::string::npos; dot = path.find('.', begin)) {
    parts.push_back(path.substr(begin, dot - begin));
    begin = dot + 1;
  }
  parts.push_back(path.substr(begin));
  return parts;
}

// Value `index` of repeated scalar `field` of `message` as text, its value when index is -1
// (the default when unset): strings raw, the rest as text format writes them.
std::string ValueText(const pb::Message& message, const pb::FieldDescriptor& field, int index) {
  const pb::Reflection& reflection = *message.GetReflection();
  if (field.cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING) {
    return index < 0 ? reflection.GetString(message, &field)
                     : reflection.GetRepeatedString(message, &field, index);
  }
  std::string text;
  pb::TextFormat::PrintFieldValueToString(message, &field, index, &text);
  return text;
}

}  // namespace

std::string FieldText(const pb::Message& message, const std::string& path) {
  const std::vector<std::string> parts = SplitPath(path);
  const pb::Message* owner = &message;
  const pb::FieldDescriptor* field = nullptr;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (field != nullptr) {
      if (field->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE || field->is_repeated()) {
        throw ConfigError(fmt::format("{}: unknown field '{}' ({} is not a single message)", path,
                                      parts[i], field->name()));
      }
      owner = &owner->GetReflection()->GetMessage(*owner, field);
    }
    field = owner->GetDescriptor()->FindFieldByName(parts[i]);
    if (field == nullptr) {
      throw ConfigError(fmt::format("{}: unknown field '{}' (no such field in {})", path, parts[i],
                                    owner->GetDescriptor()->full_name()));
    }
  }
  if (field->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
    throw ConfigError(fmt::format("{}: a message, not a value (name one of its fields)", path));
  }
  if (!field->is_repeated()) return ValueText(*owner, *field, -1);
  std::string joined;
  for (int i = 0; i < owner->GetReflection()->FieldSize(*owner, field); ++i) {
    if (i > 0) joined += ',';
    joined += ValueText(*owner, *field, i);
  }
  return joined;
}

}  // namespace socnav::common

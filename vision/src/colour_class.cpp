#include "touchline/vision/colour_class.hpp"

#include "touchline/field/field.hpp"

namespace touchline::vision {

std::optional<ColourClass> colour_class_named(std::string_view name) {
  const auto& names = field::color_names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<ColourClass>(i + 1);
  }
  return std::nullopt;
}

std::string colour_class_name(ColourClass c) {
  const auto& names = field::color_names();
  if (c == kUnknown || c > names.size()) return "unknown";
  return names[c - 1];
}

std::size_t colour_class_count() { return field::color_names().size() + 1; }

}  // namespace touchline::vision

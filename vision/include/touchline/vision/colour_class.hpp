#pragma once
// The colour classes every vision stage speaks: a pixel is one of the named colours a
// field file may paint (field::color_names(): green carpet, white lines, orange ball,
// yellow and blue goals, pink and other pole segments, black robots, ...), or unknown.
// A class is a small integer so that a lookup table and a class image hold one byte per
// entry: 0 is unknown, 1 + i is field::color_names()[i].

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace touchline::vision {

using ColourClass = std::uint8_t;
inline constexpr ColourClass kUnknown = 0;
inline constexpr std::size_t kMaxClasses = 16;  // unknown and up to 15 colours

// The class of a field colour name ("orange"), or nullopt for a name the field files do
// not know.
std::optional<ColourClass> colour_class_named(std::string_view name);
// "unknown", or the colour's name.
std::string colour_class_name(ColourClass c);
// How many classes there are, unknown included.
std::size_t colour_class_count();

}  // namespace touchline::vision

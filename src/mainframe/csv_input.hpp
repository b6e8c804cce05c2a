#pragma once
// CSV input shared by the state-vector reader (svx_csv.cpp) and the command-sequence reader
// (command_sequence.cpp): one strict dialect, no spaces around fields, a trailing CR dropped.

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace flatfloor::mainframe::csv {

std::string_view without_carriage_return(std::string_view line);

// Every comma separates: "a,,b" is three fields, the middle one empty.
std::vector<std::string_view> split_fields(std::string_view line);

// The field as a finite double; a leading '+' is taken (people write it). Otherwise nullopt, and
// `error` says what is wrong in words that quote the field.
std::optional<double> parse_finite(std::string_view field, std::string& error);

// The file opened for reading; throws InputError naming it if it is a folder or cannot be opened.
std::ifstream open(const std::filesystem::path& file);

}  // namespace flatfloor::mainframe::csv

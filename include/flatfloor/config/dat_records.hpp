#pragma once
// The report's .DAT layouts (Appendices 3 and 7): one value per record (line), read in the order
// of the FORTRAN READs. A record is "number [anything]": the F15.8/I1/I2 reads took the leading
// field and ignored the comment after it; a D exponent (double precision) is read as E.

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "flatfloor/config/field_table.hpp"

namespace flatfloor::config {

// Reads a .DAT file record by record; errors name file:line. Running out of records, or having
// records left over, is left to the caller to word, since only it knows the file's layout.
class DatReader {
 public:
  // A file that cannot be opened is a ConfigError.
  explicit DatReader(const std::filesystem::path& file);

  // Reads the next record into component `component` of `f`; false if the file has ended.
  template <typename Config>
  bool read(const Field<Config>& f, Config& c, std::size_t component) {
    const auto value = next_number(f.component_name(component));
    if (value) f.store(c, component, *value, where());
    return value.has_value();
  }

  int records_read() const { return line_; }

  // The line of the first record after those read, if there is one; blank lines do not count.
  std::optional<int> line_of_extra_record();

 private:
  // The next record's number, nullopt at the end of the file.
  std::optional<double> next_number(const std::string& component);
  std::string where() const;

  std::filesystem::path file_;
  std::ifstream in_;
  int line_ = 0;
};

}  // namespace flatfloor::config

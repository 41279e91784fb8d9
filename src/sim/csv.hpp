// The rows of a time-series CSV file, formatted in one pass.
//
// Each double is written as printf's "%.17g" (std::to_chars with chars_format::general and
// precision 17, which the standard defines as printf's conversion in the C locale): 17 significant
// digits round-trip every double exactly. NaN is written "nan" whatever its sign bit, as Python's
// "%.17g" writes it (printf may write "-nan"); the integer columns as "%d". Columns are separated
// by commas, rows end with '\n'. The bytes equal np.savetxt(fmt=["%.17g"] * F + ["%d"] * I,
// delimiter=","), row for row (tests/python/test_fast_paths.py).
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

namespace gazectl::sim {

// Appends the rows of a row-major (rows x nf) double block and a (rows x ni) int64 block.
inline void append_csv_rows(const double* f, long nf, const std::int64_t* ints, long ni, long rows,
                            std::string* out) {
  char buf[40];
  for (long r = 0; r < rows; ++r) {
    const double* fr = f + r * nf;
    const std::int64_t* ir = ints + r * ni;
    for (long c = 0; c < nf; ++c) {
      if (c) out->push_back(',');
      const double v = fr[c];
      if (std::isnan(v)) {
        out->append("nan");
        continue;
      }
      const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17);
      out->append(buf, res.ptr);
    }
    for (long c = 0; c < ni; ++c) {
      if (nf || c) out->push_back(',');
      const auto res = std::to_chars(buf, buf + sizeof buf, ir[c]);
      out->append(buf, res.ptr);
    }
    out->push_back('\n');
  }
}

}  // namespace gazectl::sim

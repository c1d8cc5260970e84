#include "touchline/executive/trace_hash.hpp"

#include <cstdio>

namespace touchline::executive {

std::string TraceHasher::hex() const {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(state_));
  return buf;
}

}  // namespace touchline::executive

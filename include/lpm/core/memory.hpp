#pragma once
// What the machine has: used to refuse scenes and factors that would not fit.
#include <cstddef>

namespace lpm::core {

/// Available physical memory (MemAvailable of /proc/meminfo), or 0 if unknown.
std::size_t available_memory_bytes();

}  // namespace lpm::core

#include <palpate/framework/process_settings.hpp>

#include <malloc.h>

namespace palpate {

void apply_process_settings() {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

}  // namespace palpate

// Process-wide settings, owned by the process (the container, or a benchmark that stands in
// for one), never by a component.
#pragma once

namespace palpate {

/// Keep big freed blocks in the heap: glibc unmaps blocks over 128 kB at once, and every next
/// scene build or point cloud would page-fault its memory back in (docs/dev-notes.md).
void apply_process_settings();

}  // namespace palpate

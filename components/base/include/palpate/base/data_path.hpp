// Where palpate's data lives, for installed and built binaries alike.
//
// Data (URDFs, scenes, meshes, the QoS file, scenarios, recordings) is installed under
// `<prefix>/share/palpate/` and found relative to the library that holds this code
// (`<prefix>/lib/libpalpate_base.so`), so an install copied elsewhere still finds its own data
// and no path of the source tree is compiled in. The build tree has the same layout
// (`build/palpate/lib/`, `build/palpate/share/palpate/`), so tests run from it unchanged.
#pragma once

#include <string>

namespace palpate {

/// The data directory: $PALPATE_DATA_DIR if set, else `share/palpate` beside the `lib/` that
/// holds libpalpate_base.so. Throws std::runtime_error naming the directory it looked for if
/// that does not exist.
const std::string& data_dir();

/// A path as a user means it: absolute stays as it is; a relative path resolves against the
/// working directory if something exists there, else against data_dir(). Does not check
/// that the result exists (the caller's loader names a missing file).
std::string resolve_data_path(const std::string& path);

}  // namespace palpate

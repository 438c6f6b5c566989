// Graph files as the container reads them: palpate::load_process_spec
// (components/container/process_spec.cpp), the spec bringup/launch hands each container
// process (`--spec FILE`, the resolved part of a graph file), and single_component_spec's
// parameter file (`--params FILE`).
//
// Input: the spec file (byte 0 odd: read as a parameter file instead).
// Allowed: std::runtime_error naming the file (its header: "Throws std::runtime_error naming the
// file and the key at fault"). Checked: a spec that loads has components.
#include "fuzz_support.hpp"

#include "process_spec.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  setenv("PALPATE_DATA_DIR", palpate::fuzz::scratch_dir().c_str(), 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const bool params_file = data[0] & 1;
  const std::string path = palpate::fuzz::write_scratch(params_file ? "params.yaml" : "spec.yaml", data + 1, size - 1);
  try {
    const palpate::ProcessSpec spec = params_file ? palpate::single_component_spec("palpate::Collision", "", path)
                                                  : palpate::load_process_spec(path);
    if (spec.components.empty()) palpate::fuzz::finding("a spec without components loaded");
  } catch (const std::runtime_error& e) {
    if (!std::strstr(e.what(), path.c_str()))
      palpate::fuzz::finding(std::string("the error does not name the file: ") + typeid(e).name() + ": " + e.what());
  } catch (...) {
    palpate::fuzz::unexpected_exception("palpate::load_process_spec");
  }
  return 0;
}

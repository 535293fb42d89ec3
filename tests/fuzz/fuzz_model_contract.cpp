// The model contract (host/segmenters/model_contract.h): the JSON beside an
// ONNX model that says what its tensors mean.
#include "fuzz_support.h"
#include "host/scan/scan_source.h"
#include "host/segmenters/model_contract.h"

using namespace semfuse;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_clean<host::ScanError>("input.json", [&] {
    const host::ModelContract c = host::ModelContract::parse(text, "input.json");
    if (c.inputs.empty() || c.classes.empty()) fuzz::finding("a contract without inputs or classes was accepted");
  });
  return 0;
}

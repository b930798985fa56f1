// libFuzzer target: the namer vocabulary file (fungraph-build --namer vocab).
#include "fungraph/io/namer_vocabulary.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fungraph::fuzz::WriteInput(data, size, "vocabulary.json");
  return fungraph::fuzz::Expect([&] { fungraph::io::ReadNamerVocabulary(path); });
}

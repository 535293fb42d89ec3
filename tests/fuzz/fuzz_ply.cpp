// semfuse's one PLY reader (host/scan/ply_reader.h): the header, then the
// data twice, once asking for every property the header declares and once
// for the usual few (so that the skipping paths run too). Every column must
// hold one value per record, every list one offset per record plus one.
#include "fuzz_support.h"
#include "host/scan/ply_reader.h"
#include "host/scan/scan_source.h"

using namespace semfuse;

namespace {

void check(const host::PlyContents& c, const host::PlyRequest& request) {
  for (const auto& [element, properties] : request) {
    const host::PlyElement* e = c.header.find(element);
    if (!e) continue;
    for (const std::string& name : properties) {
      const host::PlyProperty* p = e->find(name);
      if (!p) continue;
      if (p->is_list) {
        const host::PlyList& list = c.lists.at(element).at(name);
        if (list.offsets.size() != e->count + 1 || list.offsets.back() != list.items.size()) {
          fuzz::finding("list " + element + "." + name + " does not hold one offset per record");
        }
        for (size_t r = 0; r + 1 < list.offsets.size(); ++r) {
          if (list.offsets[r] > list.offsets[r + 1]) fuzz::finding("list offsets go backwards");
        }
        for (size_t i = 0; i < list.items.size(); ++i) (void)list.items[i];
      } else {
        const host::PlyColumn& column = c.scalars.at(element).at(name);
        if (column.size() != e->count) fuzz::finding("column " + element + "." + name + " is not one per record");
        for (size_t i = 0; i < column.size(); ++i) (void)column[i];
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::write_input("input.ply", data, size);
  fuzz::expect_clean<host::ScanError>(path.string(), [&] {
    const host::PlyFile file(path);
    host::PlyRequest everything;
    for (const host::PlyElement& e : file.header().elements) {
      auto& names = everything[e.name];
      for (const host::PlyProperty& p : e.properties) names.push_back(p.name);
    }
    check(file.decode(everything), everything);
    const host::PlyRequest usual{{"vertex", {"x", "y", "z", "label"}}, {"face", {"vertex_indices"}}};
    check(file.decode(usual), usual);
  });
  return 0;
}

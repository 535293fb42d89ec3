#include "host/cli/output_sets.h"

namespace semfuse::host {

OutputSet mesh_folder_outputs(const std::string& writer) {
  return {writer,
          {{"mesh.ply"},
           {"mesh.glb"},
           {"mesh.probs.npy"},
           {"mesh.probs.json"},
           {"mesh.reliability.npy"},
           {"preview.png"},
           {"eval", true},
           {"eval.json"},
           {"report.json"}}};
}

OutputSet evaluation_outputs() { return {"semfuse eval", {{"eval", true}, {"eval.json"}}}; }

OutputSet rendered_label_outputs() {
  return {"semfuse render-labels", {{"label", true}, {"color", true}, {"render_labels.json"}}};
}

}  // namespace semfuse::host

#pragma once
// What each command leaves in the folder it writes: the entries it owns
// there, in the order they are published, its last word last
// (host/runtime/output_folder.h). An owned entry a run does not write is
// removed when it publishes, so a folder never mixes two runs.

#include <string>

#include "host/runtime/output_folder.h"

namespace semfuse::host {

// `semfuse reconstruct` and `semfuse crf` (`writer`): mesh.ply, mesh.glb,
// mesh.probs.npy, mesh.probs.json, mesh.reliability.npy, preview.png, then
// report.json. Also the results `semfuse eval` writes beside them
// (eval.json, eval/), which score a mesh the new run replaces.
OutputSet mesh_folder_outputs(const std::string& writer);

// `semfuse eval`: eval/ (the benchmark file and confusion.png), then eval.json.
OutputSet evaluation_outputs();

// `semfuse render-labels`: label/ and color/ (a PNG per rendered frame),
// then render_labels.json.
OutputSet rendered_label_outputs();

}  // namespace semfuse::host

#include "server/pipeline.h"

namespace brainshift::server {

void CancelToken::throw_if_stopped() const {
  if (deadline_passed()) throw JobStopped("job deadline passed");
  if (cancelled_.load()) throw JobStopped("job cancelled");
}

bool needs_model_rebuild(std::string_view key) {
  return key.starts_with("labels.") || key.starts_with("model.") || key.starts_with("material.");
}

}  // namespace brainshift::server

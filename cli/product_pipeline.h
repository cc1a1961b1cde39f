// The product's Pipeline (server/pipeline.h): preop model building (preop/model_builder.h)
// and intraop registration (intraop/) behind the daemon's seam.
//
// Engines are cached per bundle (path, size and modification time): the K0 factorization
// and the bundle load take seconds, an acquisition must not pay them again. The last
// result's node positions are kept per bundle for "continue from the last result".
// Ready brain/tumor meshes over POLYDATA are refused (the model is meshed from the labels);
// ready MRA centrelines replace the MRA extraction.
#pragma once

#include "server/pipeline.h"

#include <memory>

namespace brainshift::cli {

std::unique_ptr<server::Pipeline> make_product_pipeline(const Parameters& defaults);

}  // namespace brainshift::cli

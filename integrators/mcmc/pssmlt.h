// pssmlt: primary sample space Metropolis light transport (Kelemen,
// Szirmay-Kalos, Antal and Csonka 2002) over pt's path sampler. A chain's
// state is the vector of numbers one pt sample draws (film position included);
// its target is the sample's value, whole paths of every length at once, but
// for the emission seen at the first hit, which is estimated apart by one
// camera ray per pixel per pass (in media times a ratio-tracked
// transmittance; metropolis.h).
// The chains, their bootstrap, mutations and splatting: metropolis.h.
// Parameters: pt's (light choice, NEE, media) and the chains' (`testbed --list`).
#pragma once

#include <memory>

#include "core/render/integrator.h"
#include "core/render/params.h"

namespace tb {

std::vector<ParamSpec> pssmltParams();
std::unique_ptr<Integrator> makePssmlt(const ParamMap& params);

}  // namespace tb

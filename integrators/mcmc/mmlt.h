// mmlt: multiplexed Metropolis light transport (Hachisuka, Kaplanyan and
// Dachsbacher 2014) over bdpt's strategies. Every chain keeps one path length
// n = 3 .. maxBounces + 2 (chains are shared among lengths by a bootstrap that
// evaluates each length; emission seen directly, n = 2, is estimated apart
// by one camera ray per pixel per pass, metropolis.h); its state is the primary samples of one light and
// one camera subpath plus a strategy number choosing (s, t), s + t = n,
// uniformly. The target is the strategy's MIS-weighted value times n
// (bdpt's connections and weights, integrators/bidirectional/bdpt.h), so the
// chain spends its time on the strategies that carry a path well.
// The chains, their bootstrap, mutations and splatting: metropolis.h.
#pragma once

#include <memory>

#include "core/render/integrator.h"
#include "core/render/params.h"

namespace tb {

std::vector<ParamSpec> mmltParams();
std::unique_ptr<Integrator> makeMmlt(const ParamMap& params);

}  // namespace tb

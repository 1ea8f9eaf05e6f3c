// A deliberate upward include: the consolidation floor reaching for the pipe
// floor above it. Compiled against the consolidation module's include tree
// (build/layers/consolidation), it must fail: "pipe/PipeMotion.h: No such
// file or directory" (CTest layering.upward_include).
#include "consolidation/Reconsolidation1D.h"
#include "pipe/PipeMotion.h"

int layering_upward() { return 0; }

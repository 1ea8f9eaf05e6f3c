// The same include tree with the module's own and lower floors only: it
// compiles (CTest layering.control), so the failure of upward.cpp is the
// upward include and nothing else.
#include "common/NewtonSystem.h"
#include "consolidation/Reconsolidation1D.h"
#include "format/StateArchive.h"

int layering_control() { return 0; }

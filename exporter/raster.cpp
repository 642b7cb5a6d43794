// The rasterizer is a template in raster_impl.h so the bake loop inlines it; this
// file keeps a non-template instantiation point for tools and tests.
#include "exporter/raster.h"

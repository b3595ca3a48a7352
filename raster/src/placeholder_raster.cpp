// Placeholder so the library has a translation unit until the module's sources land.
namespace cullkit::detail {
int raster_module_anchor = 0;
}

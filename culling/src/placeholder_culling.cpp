// Placeholder so the library has a translation unit until the module's sources land.
namespace cullkit::detail {
int culling_module_anchor = 0;
}

// OpenImageIO 2.4's PNG reader leaks one error string when libpng longjmps out of a truncated
// file (PNGInput::PngReadCallback calls geterror(), then the jump skips its destructor). That is
// upstream code; the truncated-PNG tests must still run under LeakSanitizer, which reads this
// hook from the executable. The fast unwinder stops inside OpenImageIO (no frame pointers), so
// the innermost library frame, ImageInput::geterror (which returns its string by value and leaks
// only when a longjmp skips the caller), is what can be matched. Other leaks are still reported.
extern "C" __attribute__((used)) const char* __lsan_default_suppressions() {
  return "leak:OpenImageIO_v2_4::ImageInput::geterror\n";
}

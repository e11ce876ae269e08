// Preloaded into the sanitizer test run (tests/sanitize.sh): dlclose does nothing, so a library
// Mesa or libglvnd unloads at exit stays mapped. LeakSanitizer runs after that unloading; it
// would report the unloaded driver's static allocations as leaks from "<unknown module>", which
// no suppression can name. Kept loaded, they are still reachable and not reported, and a real
// leak in a library is reported with its name. Built without instrumentation: it is preloaded
// into bash, cmake and the other uninstrumented processes of the run too.
extern "C" int dlclose(void*) { return 0; }

// The detector's own check: an OpenMP loop with a deliberate race on a shared counter, built and run exactly
// as tsan_stages is (same flags, same libomp with Archer). Its test passes only if TSan reports the race, so a
// TSan set-up that sees nothing (no instrumentation, Archer missing) cannot pass the gate silently.
#include <cstdio>

int main() {
  long counter = 0;
#pragma omp parallel for num_threads(2)
  for (int i = 0; i < 100000; ++i) counter += i % 3;  // unsynchronised on purpose
  std::printf("counter %ld\n", counter);
  return 0;
}

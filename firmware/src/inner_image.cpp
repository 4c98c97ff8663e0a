// The inner law's update in a loop over inputs the host would send, for the image's sizes and symbols.
// (The processor-in-the-loop image, with its serial channel, comes next: issue 33.)
#include <qt_core/inner.hpp>

namespace {
qt_core::InnerLaw<float> law;  // gains arrive at init from the host's parameter blob
volatile float input[12];
volatile float output[4];
}  // namespace

int main() {
  const bool saturated[4] = {false, false, false, false};
  for (;;) {
    qt_core::Active<float> x, r;
    for (int i = 0; i < 4; ++i) x.q[i] = input[i], x.q_dot[i] = input[4 + i], r.q[i] = input[8 + i];
    const qt_core::InnerCommand<float> c = law.update(x, r, 1e-3f, saturated);
    output[0] = c.thrust_n;
    for (int i = 0; i < 3; ++i) output[1 + i] = c.torque[i];
  }
}

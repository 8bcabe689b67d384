// Cancellation reaches every long stage of a design, not only the solver (issue 17): a flag
// raised during the verification (or before a stage) ends DesignController with cancelled = true,
// and VerifyGainTable / ScanLmis stop at the next speed.
#include <atomic>
#include <string>

#include <gtest/gtest.h>

#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/design.h"

namespace gyrosyn::synthesis {
namespace {

DesignSettings SmallDesign() {
  DesignSettings s;
  s.reduction.modes_per_plane = 2;
  s.synthesis.grid_points = 5;
  s.synthesis.solver = "fast";
  return s;
}

TEST(DesignCancelTest, AFlagRaisedWhenTheVerificationStartsStopsIt) {
  const model::RotorModel rotor = model::AssembleRotor(model::DefaultRotorSpec());
  std::atomic<bool> cancel{false};
  DesignRunOptions run;
  run.cancel = &cancel;
  bool saw_verifying = false;
  run.log = [&](const std::string& line) {
    if (line.rfind("verifying on ", 0) == 0) {
      saw_verifying = true;
      cancel = true;  // after the solve: only the verification can notice it
    }
  };
  const DesignOutcome out = DesignController(rotor, SmallDesign(), run);
  EXPECT_TRUE(saw_verifying);
  EXPECT_FALSE(out.ok());
  EXPECT_TRUE(out.cancelled());
  EXPECT_EQ(out.status.message(), "cancelled");

  // The same design without the flag completes and verifies every dense speed.
  cancel = false;
  run.log = nullptr;
  const DesignOutcome full = DesignController(rotor, SmallDesign(), run);
  ASSERT_TRUE(full.ok()) << full.status.message();
  EXPECT_FALSE(full.verification.cancelled);
  EXPECT_EQ(full.verification.points.size(), 41u);

  // VerifyGainTable itself: a raised flag gives an incomplete report that does not pass.
  VerificationOptions vopts;
  vopts.cancel = &cancel;
  cancel = true;
  const VerificationReport rep = VerifyGainTable(full.table, &full.full, vopts);
  EXPECT_TRUE(rep.cancelled);
  EXPECT_FALSE(rep.passed());
  EXPECT_FALSE(rep.stable());
  EXPECT_EQ(rep.verdict(), "failed");
}

TEST(DesignCancelTest, AFlagRaisedBeforeTheDesignStopsItBeforeTheReduction) {
  const model::RotorModel rotor = model::AssembleRotor(model::DefaultRotorSpec());
  std::atomic<bool> cancel{true};
  DesignRunOptions run;
  run.cancel = &cancel;
  bool logged = false;
  run.log = [&](const std::string&) { logged = true; };
  const DesignOutcome out = DesignController(rotor, SmallDesign(), run);
  EXPECT_TRUE(out.cancelled());
  EXPECT_FALSE(logged);  // stopped before the reduction (which logs its result)
}

}  // namespace
}  // namespace gyrosyn::synthesis

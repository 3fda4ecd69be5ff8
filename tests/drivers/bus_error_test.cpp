#include "swarm/drivers/bus_error.hpp"

#include <gtest/gtest.h>
#include <linux/can/error.h>

namespace swarm::drivers {
namespace {

can_frame error_frame(canid_t classes, std::uint8_t controller = 0) {
  can_frame frame{};
  frame.can_id = CAN_ERR_FLAG | classes;
  frame.can_dlc = CAN_ERR_DLC;
  frame.data[1] = controller;
  return frame;
}

TEST(BusError, DecodesEveryClass) {
  const auto report =
      decode_error_frame(error_frame(CAN_ERR_TX_TIMEOUT | CAN_ERR_LOSTARB | CAN_ERR_PROT |
                                     CAN_ERR_TRX | CAN_ERR_ACK | CAN_ERR_BUSERROR));
  EXPECT_TRUE(report.tx_timeout);
  EXPECT_TRUE(report.lost_arbitration);
  EXPECT_TRUE(report.protocol_violation);
  EXPECT_TRUE(report.transceiver_problem);
  EXPECT_TRUE(report.no_ack);
  EXPECT_TRUE(report.bus_error);
  EXPECT_FALSE(report.bus_off);
  EXPECT_FALSE(report.controller_problem);
  EXPECT_FALSE(report.state_known);
}

TEST(BusError, ControllerStatesFollowTheFlags) {
  auto report = decode_error_frame(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING));
  EXPECT_TRUE(report.controller_problem);
  EXPECT_TRUE(report.state_known);
  EXPECT_EQ(report.state, BusState::kErrorWarning);
  report = decode_error_frame(
      error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_RX_WARNING));
  EXPECT_EQ(report.state, BusState::kErrorPassive);
  report = decode_error_frame(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE));
  EXPECT_EQ(report.state, BusState::kErrorActive);
  report = decode_error_frame(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW));
  EXPECT_FALSE(report.state_known);
  EXPECT_EQ(report.controller_flags, CAN_ERR_CRTL_RX_OVERFLOW);
}

TEST(BusError, BusOffWinsAndRestartReturnsToActive) {
  auto report = decode_error_frame(error_frame(CAN_ERR_BUSOFF | CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE));
  EXPECT_TRUE(report.bus_off);
  EXPECT_EQ(report.state, BusState::kBusOff);
  report = decode_error_frame(make_bus_off_frame());
  EXPECT_TRUE(report.bus_off);
  EXPECT_TRUE(is_error_frame(make_bus_off_frame()));
  report = decode_error_frame(make_restarted_frame());
  EXPECT_TRUE(report.restarted);
  EXPECT_EQ(report.state, BusState::kErrorActive);
}

TEST(BusError, ErrorCountersOnlyWhenFlagged) {
  can_frame frame = error_frame(CAN_ERR_CNT);
  frame.data[6] = 97;
  frame.data[7] = 128;
  auto report = decode_error_frame(frame);
  EXPECT_TRUE(report.has_counters);
  EXPECT_EQ(report.tx_error_count, 97);
  EXPECT_EQ(report.rx_error_count, 128);
  frame.can_id = CAN_ERR_FLAG | CAN_ERR_PROT;
  EXPECT_FALSE(decode_error_frame(frame).has_counters);
}

TEST(BusError, ShortErrorFrameHasNoDetails) {
  can_frame frame = error_frame(CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_CRTL_TX_PASSIVE);
  frame.can_dlc = 2;
  const auto report = decode_error_frame(frame);
  EXPECT_TRUE(report.controller_problem);
  EXPECT_EQ(report.controller_flags, 0);
  EXPECT_FALSE(report.has_counters);
  EXPECT_FALSE(report.state_known);
}

TEST(BusError, BusOffAndErrorPassiveAreTheStatesNotToRelyOn) {
  EXPECT_TRUE(is_bus_off_or_error_passive(BusState::kBusOff));
  EXPECT_TRUE(is_bus_off_or_error_passive(BusState::kErrorPassive));
  EXPECT_FALSE(is_bus_off_or_error_passive(BusState::kErrorWarning));
  EXPECT_FALSE(is_bus_off_or_error_passive(BusState::kErrorActive));
}

TEST(BusError, AReportSaysIfItPutsTheControllerBusOffOrErrorPassive) {
  const auto reports = [](const can_frame& frame) {
    return decode_error_frame(frame).is_bus_off_or_error_passive();
  };
  EXPECT_TRUE(reports(make_bus_off_frame()));
  EXPECT_TRUE(reports(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE)));
  EXPECT_TRUE(reports(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE)));
  EXPECT_FALSE(reports(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING)));
  EXPECT_FALSE(reports(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE)));
  EXPECT_FALSE(reports(make_restarted_frame()));
  EXPECT_FALSE(reports(error_frame(CAN_ERR_TX_TIMEOUT | CAN_ERR_ACK)));  // says no state
  can_frame short_frame = error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE);
  short_frame.can_dlc = 2;  // the passive flag is not there to read
  EXPECT_FALSE(reports(short_frame));
  // The bus-off class alone counts; a state the frame did not give does not.
  BusErrorReport bus_off_only;
  bus_off_only.bus_off = true;
  EXPECT_TRUE(bus_off_only.is_bus_off_or_error_passive());
  BusErrorReport state_unknown;
  state_unknown.state = BusState::kErrorPassive;
  EXPECT_FALSE(state_unknown.is_bus_off_or_error_passive());
}

TEST(BusError, StatesHaveNames) {
  EXPECT_EQ(describe(BusState::kBusOff), "bus-off");
  EXPECT_EQ(describe(BusState::kErrorPassive), "error-passive");
}

}  // namespace
}  // namespace swarm::drivers

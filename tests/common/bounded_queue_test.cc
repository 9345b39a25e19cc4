#include "evp/common/bounded_queue.h"

#include <gtest/gtest.h>

#include <thread>

#include "evp/common/stop_token.h"

namespace evp {
namespace {

TEST(BoundedQueue, DropOldestKeepsNewest) {
  BoundedQueue<int> q(2, OverflowPolicy::kDropOldest);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(q.Push(i));
  EXPECT_EQ(q.dropped(), 3u);
  EXPECT_EQ(*q.Pop(), 3);
  EXPECT_EQ(*q.Pop(), 4);
  EXPECT_FALSE(q.TryPop().has_value());
}

TEST(BoundedQueue, CloseWakesConsumerAndDrains) {
  BoundedQueue<int> q(4);
  q.Push(7);
  std::thread t([&] { q.Close(); });
  t.join();
  EXPECT_EQ(*q.Pop(), 7);
  EXPECT_FALSE(q.Pop().has_value());
  EXPECT_FALSE(q.Push(1));
}

TEST(BoundedQueue, BlockingProducerWaitsForRoom) {
  BoundedQueue<int> q(1);
  q.Push(1);
  std::thread producer([&] { q.Push(2); });
  EXPECT_EQ(*q.Pop(), 1);
  producer.join();
  EXPECT_EQ(*q.Pop(), 2);
}

TEST(StopToken, WaitReturnsWhenStopped) {
  StopToken token;
  EXPECT_FALSE(token.WaitFor(std::chrono::microseconds(1000)));
  std::thread t([&] { token.RequestStop(); });
  EXPECT_TRUE(token.WaitFor(std::chrono::seconds(5)));
  t.join();
  EXPECT_TRUE(token.StopRequested());
}

}  // namespace
}  // namespace evp

#include "vdb/MeshConsumerThread.h"

namespace aniso {

MeshConsumerThread::MeshConsumerThread(const MeshConsumer& consumer, std::unique_ptr<const MeshSource> mesh)
    : mMesh(std::move(mesh)), mThread([this, consumer] {
          try {
              consumer(*mMesh);
          } catch (...) {
              mError = std::current_exception();
          }
          mFinished.store(true, std::memory_order_release);
      }) {}

MeshConsumerThread::~MeshConsumerThread() {
    if (mThread.joinable()) mThread.join();
}

void MeshConsumerThread::finish() {
    if (mThread.joinable()) mThread.join();
    if (mError) std::rethrow_exception(std::exchange(mError, nullptr));
}

}  // namespace aniso

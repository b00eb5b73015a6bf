// igtl_peer.cxx - OpenIGTLink (reference library, 1.11) test peer for needlesteer.
//
// Usage: igtl_peer PORT N [ACCEPT_TIMEOUT_S]
//
// Listens on PORT (0 = any free port; the bound port is printed on stderr as
// "LISTENING <port>"), accepts ONE client, then for i = 0..N-1 at 20 Hz sends
//   TRANSFORM NeedleTipToReference : identity rotation, translation (0, 0.1 i, 5 + 0.1 i)
//   TRANSFORM NeedleBaseToRobot    : rotation about z by 0 (identity), translation (0, 0, 5 + 0.1 i)
// both with header timestamp = now (igtl::TimeStamp::GetTime()).
// Concurrently (receiver thread) every incoming message is read with
// igtl::MessageHeader, its body CRC checked with Unpack(1), and one line is
// printed to stdout (flushed):
//   NeedleCommand <content>   STRING whose device name is NeedleCommand
//   POINT <device> <n> <name0> <x0> <y0> <z0> <name_last> <x> <y> <z>
//                             POINT list, read with igtl::PointMessage (n points,
//                             the first and the last)
//   OTHER <type> <device>     any other message (CRC ok)
//   CRCFAIL <type>            body CRC mismatch
//   BADHEADER <version>       header the library cannot unpack (1.11: any header
//                             version != 1); the connection is then closed,
//                             because the library cannot skip the body
// Diagnostics (header version of each received message, counts) go to stderr.
// Exit status: 0 after sending N and then either the client disconnecting or
// a 2 s grace period; 1 if the client went away before N were sent; 3 after
// BADHEADER; 2 on
// usage / socket errors or if nobody connected within ACCEPT_TIMEOUT_S (30).

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>

#include "igtlMessageBase.h"
#include "igtlMessageHeader.h"
#include "igtlPointMessage.h"
#include "igtlServerSocket.h"
#include "igtlStringMessage.h"
#include "igtlTimeStamp.h"
#include "igtlTransformMessage.h"

namespace {

// igtl::Socket keeps its descriptor protected; this reads it (needed for
// TCP_NODELAY and for shutdown() to wake the blocked receiver thread).
struct SocketFd : igtl::Socket {
  static int Get(igtl::Socket* s) { return s->*(&SocketFd::m_SocketDescriptor); }
};

std::atomic<bool> g_disconnected(false);
std::atomic<bool> g_badheader(false);
std::mutex g_out;

void Out(const std::string& line) {
  std::lock_guard<std::mutex> lk(g_out);
  std::fwrite(line.data(), 1, line.size(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

std::string Trim(const char* s, size_t max) {
  size_t n = strnlen(s, max);
  return std::string(s, n);
}

void Receiver(igtl::Socket* socket, int fd) {
  igtl::MessageHeader::Pointer hdr = igtl::MessageHeader::New();
  long n_msgs = 0, n_crcfail = 0, n_v2 = 0;
  while (true) {
    hdr->InitPack();
    int r = socket->Receive(hdr->GetPackPointer(), hdr->GetPackSize());
    if (r != hdr->GetPackSize()) break;  // 0: EOF/error (or shutdown by main)
    const unsigned char* raw = static_cast<const unsigned char*>(hdr->GetPackPointer());
    int version = (raw[0] << 8) | raw[1];  // 1.11 does not expose it
    ++n_msgs;
    if (version != 1) ++n_v2;
    int hr = hdr->Unpack();
    if (!(hr & igtl::MessageHeader::UNPACK_HEADER)) {
      // OpenIGTLink 1.11 only unpacks header version 1: for anything else it
      // leaves type/device empty and body size 0, so the body would be read as
      // the next header. The stream cannot be resynchronised: report and drop.
      Out("BADHEADER " + std::to_string(version));
      std::fprintf(stderr, "[igtl_peer] header version %d not understood by OpenIGTLink 1.11; closing\n", version);
      g_badheader = true;
      shutdown(fd, SHUT_RDWR);
      break;
    }
    std::string type = Trim(hdr->GetDeviceType(), 12);
    std::string device = Trim(hdr->GetDeviceName(), 20);
    std::fprintf(stderr, "[igtl_peer] rx header_version=%d type=%s device=%s body=%d\n", version,
                 type.c_str(), device.c_str(), hdr->GetBodySizeToRead());

    igtl::MessageBase::Pointer msg;
    igtl::StringMessage::Pointer str;
    igtl::PointMessage::Pointer pts;
    if (type == "STRING") {
      str = igtl::StringMessage::New();
      msg = str;
    } else if (type == "POINT") {
      pts = igtl::PointMessage::New();
      msg = pts;
    } else {
      msg = igtl::MessageBase::New();  // generic: body is only received and CRC-checked
    }
    msg->SetMessageHeader(hdr);
    msg->AllocatePack();
    if (msg->GetPackBodySize() > 0) {
      int rb = socket->Receive(msg->GetPackBodyPointer(), msg->GetPackBodySize());
      if (rb != msg->GetPackBodySize()) break;
    }
    int c = msg->Unpack(1);
    if (!(c & igtl::MessageHeader::UNPACK_BODY) && msg->GetPackBodySize() > 0) {
      ++n_crcfail;
      Out("CRCFAIL " + type);
      continue;
    }
    if (pts.IsNotNull()) {
      int n = pts->GetNumberOfPointElement();
      std::string line = "POINT " + device + " " + std::to_string(n);
      for (int k : {0, n - 1}) {
        if (n == 0) break;
        igtl::PointElement::Pointer e;
        pts->GetPointElement(k, e);
        igtlFloat32 xyz[3];
        e->GetPosition(xyz);
        char buf[160];
        std::snprintf(buf, sizeof buf, " %s %.4f %.4f %.4f", e->GetName(), xyz[0], xyz[1], xyz[2]);
        line += buf;
      }
      Out(line);
    } else if (str.IsNotNull() && device == "NeedleCommand") {
      std::fprintf(stderr, "[igtl_peer] STRING encoding=%u\n", (unsigned)str->GetEncoding());
      Out(std::string("NeedleCommand ") + str->GetString());
    } else {
      Out("OTHER " + type + " " + device);
    }
  }
  std::fprintf(stderr, "[igtl_peer] client disconnected (received %ld messages, %ld with header version != 1, %ld CRC failures)\n",
               n_msgs, n_v2, n_crcfail);
  g_disconnected = true;
}

bool SendTransform(igtl::Socket* socket, igtl::TransformMessage* msg, const char* device,
                   float tx, float ty, float tz, igtl::TimeStamp::Pointer& ts) {
  igtl::Matrix4x4 m;
  igtl::IdentityMatrix(m);
  m[0][3] = tx;
  m[1][3] = ty;
  m[2][3] = tz;
  msg->SetDeviceName(device);
  msg->SetMatrix(m);
  msg->SetTimeStamp(ts);
  msg->Pack();
  return socket->Send(msg->GetPackPointer(), msg->GetPackSize()) == 1;
}

}  // namespace

int main(int argc, char* argv[]) {
  if (argc < 3 || argc > 4) {
    std::cerr << "Usage: " << argv[0] << " PORT N [ACCEPT_TIMEOUT_S]" << std::endl;
    return 2;
  }
  std::signal(SIGPIPE, SIG_IGN);
  int port = std::atoi(argv[1]);
  long n = std::atol(argv[2]);
  double accept_timeout = argc == 4 ? std::atof(argv[3]) : 30.0;

  igtl::ServerSocket::Pointer server = igtl::ServerSocket::New();
  if (server->CreateServer(port) < 0) {
    std::cerr << "[igtl_peer] cannot create server socket on port " << port << std::endl;
    return 2;
  }
  std::fprintf(stderr, "LISTENING %d\n", server->GetServerPort());
  std::fflush(stderr);

  igtl::Socket::Pointer socket;
  auto t_accept = std::chrono::steady_clock::now();
  while (socket.IsNull()) {
    socket = server->WaitForConnection(200);
    if (socket.IsNull() && std::chrono::duration<double>(std::chrono::steady_clock::now() - t_accept).count() >
                               accept_timeout) {
      std::cerr << "[igtl_peer] no client within " << accept_timeout << " s" << std::endl;
      return 2;
    }
  }
  int fd = SocketFd::Get(socket.GetPointer());
  int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  std::fprintf(stderr, "[igtl_peer] client connected\n");

  std::thread rx(Receiver, socket.GetPointer(), fd);

  igtl::TransformMessage::Pointer tip = igtl::TransformMessage::New();
  igtl::TransformMessage::Pointer base = igtl::TransformMessage::New();
  igtl::TimeStamp::Pointer ts = igtl::TimeStamp::New();
  auto next = std::chrono::steady_clock::now();
  long sent = 0;
  for (long i = 0; i < n; ++i) {
    std::this_thread::sleep_until(next);
    next += std::chrono::milliseconds(50);
    ts->GetTime();
    float f = 0.1f * static_cast<float>(i);
    if (!SendTransform(socket, tip, "NeedleTipToReference", 0.0f, f, 5.0f + f, ts)) break;
    if (!SendTransform(socket, base, "NeedleBaseToRobot", 0.0f, 0.0f, 5.0f + f, ts)) break;
    ++sent;
  }
  std::fprintf(stderr, "[igtl_peer] sent %ld of %ld transform pairs\n", sent, n);

  // grace: wait for the client to disconnect, at most 2 s
  auto grace_end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (!g_disconnected && std::chrono::steady_clock::now() < grace_end)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (!g_disconnected) std::fprintf(stderr, "[igtl_peer] grace period over, closing\n");
  shutdown(fd, SHUT_RDWR);  // wakes the receiver if it is still blocked
  rx.join();
  socket->CloseSocket();
  server->CloseSocket();
  if (g_badheader) return 3;
  return sent == n ? 0 : 1;
}

"""Delay, jitter and reordering for packets on loopback, in userspace: netem's delay, which this
kernel lacks (no sch_netem), made from an iptables NFQUEUE rule and this program. It binds to
a netfilter queue over a raw netlink socket (the kernel's nfnetlink_queue protocol; no library
needed) and lets each queued packet go (NF_ACCEPT) only DELAY ± JITTER ms after it came,
drawn uniformly and independently per packet, so packets sent closer together than the jitter
overtake each other: reordering, as netem's jitter gives. Run it as root inside a network
namespace; tools/faults/run.sh does.

    delay.py QUEUE DELAY_MS JITTER_MS SEED STATS_FILE

On SIGTERM it lets every held packet go, writes one line to STATS_FILE ("packets N reordered R
delay_min_ms A delay_max_ms B") and exits. A packet is counted reordered when it is let go
before one that came before it.
"""
import heapq
import os
import random
import select
import signal
import socket
import struct
import sys
import time

NETLINK_NETFILTER = 12
NFNL_SUBSYS_QUEUE = 3
NFQNL_MSG_PACKET, NFQNL_MSG_VERDICT, NFQNL_MSG_CONFIG = 0, 1, 2
NFQA_CFG_CMD, NFQA_CFG_PARAMS, NFQA_CFG_QUEUE_MAXLEN = 1, 2, 3
NFQNL_CFG_CMD_BIND = 1
NFQNL_COPY_META = 1
NFQA_PACKET_HDR, NFQA_VERDICT_HDR = 1, 2
NF_ACCEPT = 1
NLM_F_REQUEST, NLM_F_ACK = 1, 4
NLMSG_ERROR = 2


def attr(kind, payload):
    length = 4 + len(payload)
    return struct.pack("=HH", length, kind) + payload + b"\0" * ((4 - length % 4) % 4)


class Queue:
    def __init__(self, number):
        self.number = number
        self.sock = socket.socket(socket.AF_NETLINK, socket.SOCK_RAW, NETLINK_NETFILTER)
        self.sock.bind((0, 0))
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        self.seq = 0

    def send(self, msg_type, attrs, ack=False):
        self.seq += 1
        body = struct.pack("!BBH", socket.AF_UNSPEC, 0, self.number) + b"".join(attrs)
        flags = NLM_F_REQUEST | (NLM_F_ACK if ack else 0)
        header = struct.pack("=IHHII", 16 + len(body), (NFNL_SUBSYS_QUEUE << 8) | msg_type, flags,
                             self.seq, 0)
        self.sock.send(header + body)
        if ack:
            self.expect_ack()

    def expect_ack(self):
        data = self.sock.recv(65536)
        _, kind, _, _, _ = struct.unpack_from("=IHHII", data)
        if kind == NLMSG_ERROR:
            (error,) = struct.unpack_from("=i", data, 16)
            if error != 0:
                sys.exit(f"delay.py: the kernel refused queue {self.number}: {os.strerror(-error)}")

    def bind(self):
        self.send(NFQNL_MSG_CONFIG, [attr(NFQA_CFG_CMD, struct.pack("!BBH", NFQNL_CFG_CMD_BIND, 0,
                                                                     socket.AF_INET))], ack=True)
        self.send(NFQNL_MSG_CONFIG, [attr(NFQA_CFG_PARAMS, struct.pack("!IB", 0, NFQNL_COPY_META))],
                  ack=True)
        self.send(NFQNL_MSG_CONFIG, [attr(NFQA_CFG_QUEUE_MAXLEN, struct.pack("!I", 20000))], ack=True)

    def accept(self, packet_id):
        self.send(NFQNL_MSG_VERDICT, [attr(NFQA_VERDICT_HDR, struct.pack("!II", NF_ACCEPT, packet_id))])

    def packets(self):
        """The ids of the packets in one read from the socket."""
        data = self.sock.recv(1 << 20)
        ids = []
        offset = 0
        while offset + 16 <= len(data):
            length, kind, _, _, _ = struct.unpack_from("=IHHII", data, offset)
            if length < 16:
                break
            if kind == (NFNL_SUBSYS_QUEUE << 8) | NFQNL_MSG_PACKET:
                at = offset + 16 + 4
                while at + 4 <= offset + length:
                    alen, akind = struct.unpack_from("=HH", data, at)
                    if alen < 4:
                        break
                    if akind & 0x7FFF == NFQA_PACKET_HDR:
                        ids.append(struct.unpack_from("!I", data, at + 4)[0])
                    at += (alen + 3) & ~3
            offset += (length + 3) & ~3
        return ids


def main():
    number, delay_ms, jitter_ms, seed, stats = (int(sys.argv[1]), float(sys.argv[2]),
                                                float(sys.argv[3]), int(sys.argv[4]), sys.argv[5])
    rng = random.Random(seed)
    queue = Queue(number)
    queue.bind()
    held = []  # (release time, arrival order, packet id)
    done = []
    signal.signal(signal.SIGTERM, lambda *_: done.append(1))
    signal.signal(signal.SIGINT, lambda *_: done.append(1))
    arrived = released = reordered = 0
    latest_released = -1
    delays = []
    print("delay.py: holding packets of queue %d for %g ± %g ms" % (number, delay_ms, jitter_ms),
          flush=True)
    while not done:
        now = time.monotonic()
        while held and held[0][0] <= now:
            _, order, packet_id = heapq.heappop(held)
            queue.accept(packet_id)
            released += 1
            if order < latest_released:
                reordered += 1
            latest_released = max(latest_released, order)
        wait = max(0.0, held[0][0] - now) if held else 0.05
        try:
            ready, _, _ = select.select([queue.sock], [], [], min(wait, 0.05))
        except InterruptedError:
            continue
        if ready:
            try:
                ids = queue.packets()
            except OSError as e:  # ENOBUFS: the kernel dropped some of the queue's messages
                print(f"delay.py: {e}", file=sys.stderr, flush=True)
                continue
            now = time.monotonic()
            for packet_id in ids:
                d = delay_ms + rng.uniform(-jitter_ms, jitter_ms)
                delays.append(d)
                heapq.heappush(held, (now + d / 1000, arrived, packet_id))
                arrived += 1
    for _, _, packet_id in held:
        queue.accept(packet_id)
    with open(stats, "w") as f:
        f.write("packets %d reordered %d delay_min_ms %.1f delay_max_ms %.1f\n" % (
            arrived, reordered, min(delays, default=0), max(delays, default=0)))


if __name__ == "__main__":
    main()

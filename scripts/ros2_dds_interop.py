"""The other side of hri-ros2's DDS test, with Eclipse Cyclone DDS (an independent implementation).

Usage: ros2_dds_interop.py SECONDS. On loopback only (see CYCLONE_CONFIG), it subscribes to rt/cmd_vel,
rt/map and rt/v_pack (what hri-ros2 publishes) and publishes the samples below on rt/test/cmd_vel,
rt/test/map and rt/test/v_pack every 0.2 s, until it has received one of each and published for two
seconds more, or SECONDS pass. It prints one JSON line per topic received ({"topic", "value"}) and exits 1
if something did not arrive.
"""
import dataclasses
import json
import os
import sys
import time

CYCLONE_CONFIG = """<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface name="lo"/></Interfaces>
<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>
<MaxAutoParticipantIndex>30</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery>
<Internal><SocketReceiveBufferSize min="4MiB"/></Internal></Domain></CycloneDDS>"""
os.environ["CYCLONEDDS_URI"] = CYCLONE_CONFIG

sys.path.insert(0, os.path.dirname(__file__))
from ros2_interop import (Detection, Header, MapMetaData, OccupancyGrid, Point, Pose, Quaternion,  # noqa: E402
                          RegionOfInterest, Time, Twist, Vector3, VPack)
from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

CDR = Policy.DataRepresentation(use_cdrv0_representation=True, use_xcdrv2_representation=False)
RELIABLE = Policy.Reliability.Reliable(duration(seconds=1))


def samples():
    """What we publish; the Rust test expects exactly these values."""
    twist = Twist(Vector3(-0.75, 0.0, 0.0), Vector3(0.0, 0.0, 0.5))
    grid = OccupancyGrid(
        Header(Time(3, 500), "map"),
        MapMetaData(Time(3, 500), 0.1, 4, 2, Pose(Point(1.0, -2.0, 0.0), Quaternion(0.0, 0.0, 0.0, 1.0))),
        [0, 100, -1, 50, 0, 0, 100, 100])
    vpack = VPack(Header(Time(4, 0), "base_link"), 21, 5,
                  [Detection("green plant", 2.5, 0.25, 0.875)], [RegionOfInterest(1, 2, 3, 4, False)])
    return {"cmd_vel": (Twist, twist, Qos(RELIABLE, CDR)),
            "map": (OccupancyGrid, grid, Qos(RELIABLE, Policy.Durability.TransientLocal,
                                             Policy.History.KeepLast(1), CDR)),
            "v_pack": (VPack, vpack, Qos(RELIABLE, CDR))}


def main():
    limit = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
    dp = DomainParticipant(0)
    readers, writers = {}, []
    for name, (cls, value, qos) in samples().items():
        readers[name] = DataReader(dp, Topic(dp, f"rt/{name}", cls, qos=qos), qos=qos)
        writers.append((DataWriter(dp, Topic(dp, f"rt/test/{name}", cls, qos=qos), qos=qos), value))
    got, done_at, start = {}, None, time.time()
    while time.time() - start < limit:
        for w, value in writers:
            w.write(value)
        for name, r in readers.items():
            for s in r.take(10):
                if name not in got:
                    got[name] = dataclasses.asdict(s)
        if len(got) == len(readers) and done_at is None:
            done_at = time.time()
        if done_at is not None and time.time() - done_at > 2.0:
            break
        time.sleep(0.2)
    for name, value in got.items():
        print(json.dumps({"topic": name, "value": value}))
    missing = [n for n in readers if n not in got]
    if missing:
        print(f"nothing arrived on {missing} in {limit} s", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

<?xml version="1.0" encoding="UTF-8"?>
<!-- SPDX-License-Identifier: Apache-2.0 -->
<!-- An example Cyclone DDS configuration for a robot network: the robot PC
     (gkplan-bridge, the controller, the camera) and a workstation
     (gkplan-perception, operators running `gkplan topics echo`) on one wired
     LAN, discovery by unicast to listed peers. Copy it, change what the
     CHANGE comments say, and point every process at it:
       export CYCLONEDDS_URI=file:///etc/gkplan/cyclonedds.xml
     (or pass the file with ParticipantOptions::config_file or the dds-config flag).
     Use the same file, with the same domain id, on every machine. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <!-- CHANGE: the interface of the robot LAN on this machine
             (`ip -br link`). Naming it keeps DDS off Wi-Fi, docker0 and VPNs. -->
        <NetworkInterface name="eth0"/>
      </Interfaces>
      <!-- Unicast only: many robot LANs and switches drop or flood multicast.
           Set to true (and remove Peers) on a network where multicast works. -->
      <AllowMulticast>false</AllowMulticast>
      <!-- Camera frames are ~1.2 MB (640x480 bgr8 + 16UC1 depth); a larger
           UDP payload means fewer fragments. Lower it if a link has a small MTU
           and drops fragments. -->
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- Processes per machine that unicast discovery can find. -->
      <MaxAutoParticipantIndex>15</MaxAutoParticipantIndex>
      <Peers>
        <!-- CHANGE: every machine that runs gkplan nodes, by host name or
             address, this one included. -->
        <Peer address="robot-pc.example"/>
        <Peer address="workstation.example"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- Socket buffers large enough for a whole RGB-D frame, so best-effort
           camera samples are not lost in the kernel. The kernel may cap it
           (net.core.rmem_max). -->
      <SocketReceiveBufferSize min="default" max="8MB"/>
    </Internal>
  </Domain>
</CycloneDDS>

<?xml version="1.0" encoding="UTF-8"?>
<!-- SPDX-License-Identifier: Apache-2.0 -->
<!-- Cyclone DDS on this machine only: the loopback interface, no multicast,
     127.0.0.1 the only discovery peer. Every gkplan test and the demo run with
     CYCLONEDDS_URI=file://<repo>/deploy/cyclonedds/loopback.xml (or
     the dds-config flag of `gkplan topics`, or ParticipantOptions::config_file). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- Unicast discovery probes the ports of participant indices
           0..MaxAutoParticipantIndex on every peer: room for 32 gkplan
           processes per domain on this machine. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>

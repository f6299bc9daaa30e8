<?xml version="1.0" encoding="UTF-8"?>
<!-- lift: Cyclone DDS 0.10 config for every process on one host (loopback).
     Embedded in every lift binary as the default (dds.cyclone_config empty
     and no CYCLONEDDS_URI). Why each setting: docs/dds.md. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>62000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="127.0.0.1"/>
      </Peers>
      <LeaseDuration>3 s</LeaseDuration>
      <EnableTopicDiscoveryEndpoints>true</EnableTopicDiscoveryEndpoints>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="4MiB" max="64MiB"/>
      <SocketSendBufferSize min="1MiB"/>
      <Watermarks>
        <WhcHigh>16MiB</WhcHigh>
      </Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>

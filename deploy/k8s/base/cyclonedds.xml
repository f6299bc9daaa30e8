<?xml version="1.0" encoding="UTF-8"?>
<!-- lift: Cyclone DDS 0.10 config for a multi-host run with unicast peers.
     Written by `./deploy/lift config --peers HOST,HOST,...`; @VARIABLES@ are
     filled in by that command. Open UDP ports: docs/deployment.md.
     Why each setting: notes in docs/deployment.md ("Cyclone settings"). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="eth0"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>62000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>16</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="lift-learner.lift.svc.cluster.local"/>
        <Peer Address="lift-proposer.lift.svc.cluster.local"/>
        <Peer Address="lift-reward.lift.svc.cluster.local"/>
      </Peers>
      <LeaseDuration>3 s</LeaseDuration>
      <EnableTopicDiscoveryEndpoints>true</EnableTopicDiscoveryEndpoints>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="4MiB" max="64MiB"/>
      <SocketSendBufferSize min="2MiB"/>
      <Watermarks>
        <WhcHigh>16MiB</WhcHigh>
      </Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>

<?xml version="1.0" encoding="UTF-8"?>
<!-- Roundabout: a one-lane ring of radius 20 m centred on the origin, four radial arms of
     100 m (east, north, west, south); the ring nodes are where the arms meet it. -->
<nodes>
    <node id="rE" x="20.0" y="0.0" type="priority"/>
    <node id="rN" x="0.0" y="20.0" type="priority"/>
    <node id="rW" x="-20.0" y="0.0" type="priority"/>
    <node id="rS" x="0.0" y="-20.0" type="priority"/>
    <node id="aE" x="120.0" y="0.0" type="priority"/>
    <node id="aN" x="0.0" y="120.0" type="priority"/>
    <node id="aW" x="-120.0" y="0.0" type="priority"/>
    <node id="aS" x="0.0" y="-120.0" type="priority"/>
</nodes>

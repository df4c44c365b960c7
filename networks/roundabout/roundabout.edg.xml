<?xml version="1.0" encoding="UTF-8"?>
<!-- Approaches X_in / exits X_out share each arm's line (right-hand traffic, lanes spread to
     the right); the ring runs counter-clockwise with its lane centred on the 20 m circle. -->
<edges>
    <edge id="E_in" from="aE" to="rE" numLanes="1" speed="13.89" width="3.5" priority="1"/>
    <edge id="N_in" from="aN" to="rN" numLanes="1" speed="13.89" width="3.5" priority="1"/>
    <edge id="W_in" from="aW" to="rW" numLanes="1" speed="13.89" width="3.5" priority="1"/>
    <edge id="S_in" from="aS" to="rS" numLanes="1" speed="13.89" width="3.5" priority="1"/>
    <edge id="E_out" from="rE" to="aE" numLanes="1" speed="13.89" width="3.5" priority="1"/>
    <edge id="N_out" from="rN" to="aN" numLanes="1" speed="13.89" width="3.5" priority="1"/>
    <edge id="W_out" from="rW" to="aW" numLanes="1" speed="13.89" width="3.5" priority="1"/>
    <edge id="S_out" from="rS" to="aS" numLanes="1" speed="13.89" width="3.5" priority="1"/>
    <edge id="ring_EN" from="rE" to="rN" numLanes="1" speed="8.33" width="4.0" priority="2"
          spreadType="center"
          shape="20.00,0.00 19.70,3.47 18.79,6.84 17.32,10.00 15.32,12.86 12.86,15.32 10.00,17.32 6.84,18.79 3.47,19.70 0.00,20.00"/>
    <edge id="ring_NW" from="rN" to="rW" numLanes="1" speed="8.33" width="4.0" priority="2"
          spreadType="center"
          shape="0.00,20.00 -3.47,19.70 -6.84,18.79 -10.00,17.32 -12.86,15.32 -15.32,12.86 -17.32,10.00 -18.79,6.84 -19.70,3.47 -20.00,0.00"/>
    <edge id="ring_WS" from="rW" to="rS" numLanes="1" speed="8.33" width="4.0" priority="2"
          spreadType="center"
          shape="-20.00,0.00 -19.70,-3.47 -18.79,-6.84 -17.32,-10.00 -15.32,-12.86 -12.86,-15.32 -10.00,-17.32 -6.84,-18.79 -3.47,-19.70 0.00,-20.00"/>
    <edge id="ring_SE" from="rS" to="rE" numLanes="1" speed="8.33" width="4.0" priority="2"
          spreadType="center"
          shape="0.00,-20.00 3.47,-19.70 6.84,-18.79 10.00,-17.32 12.86,-15.32 15.32,-12.86 17.32,-10.00 18.79,-6.84 19.70,-3.47 20.00,0.00"/>
    <roundabout nodes="rE rN rW rS" edges="ring_EN ring_NW ring_WS ring_SE"/>
</edges>

<?xml version="1.0" encoding="UTF-8"?>
<!-- Approaches X_in (two lanes) and exits X_out (one lane) share each arm's line; the ring runs
     counter-clockwise, its two 4 m lanes centred on radii 27 m (lane 0, outer) and 23 m. -->
<edges>
    <edge id="E_in" from="aE" to="rE" numLanes="2" speed="13.89" width="3.5" priority="1"/>
    <edge id="N_in" from="aN" to="rN" numLanes="2" speed="13.89" width="3.5" priority="1"/>
    <edge id="W_in" from="aW" to="rW" numLanes="2" speed="13.89" width="3.5" priority="1"/>
    <edge id="S_in" from="aS" to="rS" numLanes="2" speed="13.89" width="3.5" priority="1"/>
    <edge id="E_out" from="rE" to="aE" numLanes="1" speed="13.89" width="3.5" priority="1"/>
    <edge id="N_out" from="rN" to="aN" numLanes="1" speed="13.89" width="3.5" priority="1"/>
    <edge id="W_out" from="rW" to="aW" numLanes="1" speed="13.89" width="3.5" priority="1"/>
    <edge id="S_out" from="rS" to="aS" numLanes="1" speed="13.89" width="3.5" priority="1"/>
    <edge id="ring_EN" from="rE" to="rN" numLanes="2" speed="9.72" width="4.0" priority="2"
          spreadType="center"
          shape="25.00,0.00 24.62,4.34 23.49,8.55 21.65,12.50 19.15,16.07 16.07,19.15 12.50,21.65 8.55,23.49 4.34,24.62 0.00,25.00"/>
    <edge id="ring_NW" from="rN" to="rW" numLanes="2" speed="9.72" width="4.0" priority="2"
          spreadType="center"
          shape="0.00,25.00 -4.34,24.62 -8.55,23.49 -12.50,21.65 -16.07,19.15 -19.15,16.07 -21.65,12.50 -23.49,8.55 -24.62,4.34 -25.00,0.00"/>
    <edge id="ring_WS" from="rW" to="rS" numLanes="2" speed="9.72" width="4.0" priority="2"
          spreadType="center"
          shape="-25.00,0.00 -24.62,-4.34 -23.49,-8.55 -21.65,-12.50 -19.15,-16.07 -16.07,-19.15 -12.50,-21.65 -8.55,-23.49 -4.34,-24.62 0.00,-25.00"/>
    <edge id="ring_SE" from="rS" to="rE" numLanes="2" speed="9.72" width="4.0" priority="2"
          spreadType="center"
          shape="0.00,-25.00 4.34,-24.62 8.55,-23.49 12.50,-21.65 16.07,-19.15 19.15,-16.07 21.65,-12.50 23.49,-8.55 24.62,-4.34 25.00,0.00"/>
    <roundabout nodes="rE rN rW rS" edges="ring_EN ring_NW ring_WS ring_SE"/>
</edges>

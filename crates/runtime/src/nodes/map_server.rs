use hri_nav::{MapLayout, OccupancyGrid};

use hri_bus::msg::{MapMsg, Message};
use hri_bus::{Context, HandlerResult, Interface, Node};

/// `map_server`: publishes the map (latched) at the start and again whenever a door opens or closes.
pub struct MapServer {
    map: OccupancyGrid,
    layout: MapLayout,
}

impl MapServer {
    /// Serves `map` (as built, doors open) with the doors of `layout`.
    pub fn new(map: OccupancyGrid, layout: MapLayout) -> MapServer {
        MapServer { map, layout }
    }
}

impl Node for MapServer {
    fn name(&self) -> &str {
        "map_server"
    }

    fn interface(&self) -> Interface {
        Interface::new(&["world/doors"], &["map"], None)
    }

    fn on_start(&mut self, ctx: &mut Context) -> HandlerResult {
        Ok(ctx.publish("map", Message::Map(MapMsg::from_grid(&self.map)))?)
    }

    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> HandlerResult {
        let Message::Door(d) = msg else { return Ok(()) };
        if d.closed {
            self.layout.close_door(&mut self.map, &d.door)?;
        } else {
            self.layout.open_door(&mut self.map, &d.door)?;
        }
        ctx.log(format!("{} {}; map updated", d.door, if d.closed { "closed" } else { "opened" }));
        Ok(ctx.publish("map", Message::Map(MapMsg::from_grid(&self.map)))?)
    }
}
